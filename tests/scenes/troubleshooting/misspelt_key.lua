-- docs/troubleshooting.md: a misspelt key (densty) in sim:pack.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:pack { region = firn.box { min = { 0, 0, 0 }, max = { 6e-3, 6e-3, 4e-3 } }, diameter = 1e-3, densty = 350,
           material = ice }
