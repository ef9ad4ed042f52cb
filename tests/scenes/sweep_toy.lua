-- A tiny scene for `firn sweep` (tests/sweep.cmake): a few layers of ice spheres on a
-- floor and one sphere sliding past them at `speed`, for 1000 steps of 1e-7 s.
-- Its results depend on the parameters: particles = 9 x layers + 1, and
-- distance = speed x time (the mover is out of reach of the others).
-- A time step far above the critical one (--set dt=1e-4) makes sim:run refuse it.
local p = firn.params { layers = 1, speed = 0.1, time = 1e-4, dt = 1e-7 }

local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = p.dt, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
local r = 0.5e-3
sim:lattice { min = { 0, 0, r }, max = { 2e-3, 2e-3, r + (p.layers - 1) * 1e-3 },
              spacing = 1e-3, radius = r, material = ice }
local mover = sim:particles { positions = { { -5e-3, 0, 5e-3 } }, radius = r, material = ice,
                              velocity = { p.speed, 0, 0 } }
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }

sim:run { time = p.time }

firn.result("particles", sim:particle_count(), "-")
firn.result("distance", sim:particle(mover.first).position[1] + 5e-3, "m", "speed x time")
firn.result("kinetic_energy", sim:kinetic_energy(), "J")
