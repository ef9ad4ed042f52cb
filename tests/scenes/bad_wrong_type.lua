-- a string where a number belongs (the call, line 2).
local ice = firn.material { density = 917, young = "9 GPa", poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }
