-- docs/troubleshooting.md: a region written in millimetres where metres belong.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:pack { region = firn.box { min = { -3, -3, 0 }, max = { 3, 3, 4 } }, diameter = 1e-3, density = 350,
           material = ice }
