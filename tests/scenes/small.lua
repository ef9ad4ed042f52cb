-- A small scene that uses the whole scene interface; run by test_scene.cpp and
-- tests/cli.cmake. Its asserts check the bindings from the Lua side.
local p = firn.params { time = 1e-3, dt = 1e-7, label = "small", verbose = false, layers = 3 }
assert(math.type(p.layers) == "integer" and type(p.label) == "string" and p.verbose == false)

local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2, rolling_friction = 0.2 }
assert(ice.density == 917 and ice.name == "ice")

-- sort_every = 1 re-sorts at every list build: particle numbers must not change.
local sim = firn.simulation { timestep = p.dt, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd" }, sort_every = 1 }
local r = 0.5e-3
local lattice = sim:lattice { min = { 0, 0, r }, max = { 2e-3, 2e-3, r + (p.layers - 1) * 1e-3 },
                              spacing = 1e-3, radius = r, material = ice }
assert(lattice.first == 1 and lattice.count == 9 * p.layers)
local movers = sim:particles { positions = { { -5e-3, 0, 5e-3 }, { 5e-3, 0, 5e-3 } }, radius = r,
                               material = ice, velocity = { 0.1, 0, 0 } }
assert(movers.first == lattice.count + 1 and movers.count == 2)

local floor = sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:cylinder { point = { 0, 0, 0 }, radius = 0.02, material = ice }
assert(floor:name() == "floor")

sim:output { every = 2e-4, fields = { "velocity", "force" } }
sim:record { file = "small.csv", every = 1e-4,
             columns = { "time", "step", "kinetic_energy", "max_speed", "particles", "contacts",
                         { "floor_fz", function() return floor:force()[3] end, "N" } } }
local calls = 0
sim:every { interval = 1e-4, call = function(s) calls = calls + 1; assert(s == sim) end }

local ts = sim:time_step()
assert(ts.chosen == p.dt and ts.fraction > 0 and ts.fraction < 1 and ts.critical > 0 and ts.limited_by ~= "")

-- Two stages of half the time each: events at the boundary fire once.
sim:run { time = p.time / 2 }
sim:run { steps = math.floor(p.time / 2 / p.dt + 0.5) }

local mover = sim:particle(movers.first)
assert(mover.radius == r and #mover.velocity == 3 and #mover.angular_velocity == 3)
firn.result("mover_x", mover.position[1], "m", "-5e-3 m + 0.1 m/s x time")
firn.result("time", sim:time(), "s")
firn.result("steps", sim:step_count(), "-")
firn.result("calls", calls, "-")
firn.result("particles", sim:particle_count(), "-")
firn.result("kinetic_energy", sim:kinetic_energy(), "J")
firn.result("max_speed", sim:max_speed(), "m/s")
