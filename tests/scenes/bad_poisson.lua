-- Poisson's ratio out of range (line 4).
local p = firn.params { poisson = 0.3 }

local ice = firn.material { density = 917, young = 9e9, poisson = 0.7, friction = 0.3, restitution = 0.2 }
