-- both a time step and a fraction of the critical one (line 5).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }

local sim = firn.simulation { timestep = 1e-7, timestep_fraction = 0.5, contact = "hertz_mindlin" }
