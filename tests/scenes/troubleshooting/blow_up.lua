-- docs/troubleshooting.md: a run forced (unsafe_timestep = true) at 5.7 x the critical
-- time step: the integration creates energy and the watchdog stops it.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 5e-6, unsafe_timestep = true, gravity = { 0, 0, -9.81 },
                              contact = "hertz_mindlin" }
local snow = sim:pack { region = firn.box { min = { 0, 0, 0 }, max = { 4e-3, 4e-3, 4e-3 } }, diameter = 1e-3,
                        density = 350, material = ice }
sim:bond { particles = snow, ratio = 0.2, stiffness = 9e10 }  -- soft bonds: the spheres set the limit
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:plane { point = { 0, 0, 4e-3 }, normal = { 0, 0, -1 }, material = ice, velocity = { 0, 0, -0.5 } }
sim:run { time = 2e-3 }
