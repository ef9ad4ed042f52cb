-- a negative radius (line 6).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }

sim:lattice { min = { 0, 0, 0 }, max = { 1e-3, 1e-3, 1e-3 }, spacing = 1e-3, radius = -0.001, material = ice }
sim:run { time = 1e-6 }
