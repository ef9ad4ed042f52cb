-- two sim:bond calls with different bond-law options in one simulation (line 9).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-8, contact = "hertz_mindlin" }
local a = sim:lattice { min = { 0, 0, 0 }, max = { 2e-3, 0, 0 }, spacing = 1e-3, radius = 0.5e-3, material = ice }
local b = sim:lattice { min = { 0, 5e-3, 0 }, max = { 2e-3, 5e-3, 0 }, spacing = 1e-3, radius = 0.5e-3,
                        material = ice }
sim:bond { particles = a, ratio = 0.2, relaxation_time = 2e-5 }

sim:bond { particles = b, ratio = 0.2 }
