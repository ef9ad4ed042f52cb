-- docs/troubleshooting.md: an output interval in the wrong unit (1e-8 s where 1e-4 s was meant).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:lattice { min = { 0, 0, 0.5e-3 }, max = { 4e-3, 4e-3, 0.5e-3 }, spacing = 1e-3, radius = 0.5e-3, material = ice }
sim:output { every = 1e-8 }
sim:run { time = 0.05 }
