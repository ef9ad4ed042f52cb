-- firn.material with a misspelt key (the call, line 2).
local ice = firn.material {
  densty = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
