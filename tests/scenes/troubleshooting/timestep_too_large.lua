-- docs/troubleshooting.md: a time step above the critical one (1e-6 s for 1 mm ice,
-- whose critical step is 8.7e-7 s): sim:run refuses it before the first step.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-6, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:pack { region = firn.box { min = { 0, 0, 0 }, max = { 4e-3, 4e-3, 4e-3 } }, diameter = 1e-3, density = 350,
           material = ice }
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:run { time = 1e-3 }
