-- a time step far above the critical one: refused by sim:run (line 7), in check too.
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-4, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:lattice { min = { 0, 0, 0 }, max = { 2e-3, 2e-3, 2e-3 }, spacing = 1e-3, radius = 0.5e-3, material = ice }
sim:output { every = 1e-3 }

sim:run { time = 1e-2 }
