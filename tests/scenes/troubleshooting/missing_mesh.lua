-- docs/troubleshooting.md: a mesh file that is not where the scene says (the folder is missing).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:tool { name = "plate", mesh = "compression_plate.stl", scale = 0.001, material = ice, at = { 0, 0, 4e-3 } }
