-- a record column that is not built in (line 5).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }

sim:record { every = 1e-6, columns = { "time", "kinetic_enrgy" } }
