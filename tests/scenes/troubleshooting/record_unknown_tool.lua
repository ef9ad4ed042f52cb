-- docs/troubleshooting.md: a record column for a tool that was not given that name.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:tool { mesh = "resources/meshes/compression_plate.stl", scale = 0.001, material = ice, at = { 0, 0, 4e-3 } }
sim:record { every = 1e-5, columns = { "time", "plate.fz" } }
