-- docs/troubleshooting.md: a method called with a dot (sim.pack) instead of a colon (sim:pack).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim.pack { region = firn.box { min = { -3e-3, -3e-3, 0 }, max = { 3e-3, 3e-3, 4e-3 } }, diameter = 1e-3,
           density = 350, material = ice }
