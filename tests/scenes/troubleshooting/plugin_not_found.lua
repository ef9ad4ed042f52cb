-- docs/troubleshooting.md: a misspelt contact law (hertz_mindln): no plugin provides it.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindln" }
