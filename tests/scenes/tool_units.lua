-- A mesh in millimetres loaded without scale: the run warns about the likely unit mistake.
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.5 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:particles { positions = { { 0, 0, 1 } }, radius = 1e-3, material = ice }
sim:tool { mesh = "../data/meshes/plate_mm.stl", material = ice, name = "mm plate" }
sim:tool { mesh = "../data/meshes/degenerate.obj", material = ice, at = { 0, 0, -1 } }
sim:run { steps = 2 }
