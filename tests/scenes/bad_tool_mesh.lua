local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.5 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:tool { mesh = "no_such_plate.stl", material = ice }
