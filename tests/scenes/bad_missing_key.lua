-- firn.material without young (line 3).

local ice = firn.material { density = 917, poisson = 0.3, friction = 0.3, restitution = 0.2 }
