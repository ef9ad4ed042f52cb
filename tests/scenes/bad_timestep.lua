-- a zero time step (line 5).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }

local sim = firn.simulation { timestep = 0, contact = "hertz_mindlin" }
