local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.5 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:tool { mesh = "../data/meshes/plate.obj", material = ice,
           stages = { { duration = 0.1, velocity = { 0, 0, -1 } },
                      { servo = { axis = { 0, 0, -1 }, force = 10, max_sped = 0.1 } } } }
