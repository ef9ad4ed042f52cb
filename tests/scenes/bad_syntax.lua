-- a Lua syntax error (line 4).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }
local x = = 1
