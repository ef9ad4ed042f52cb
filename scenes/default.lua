-- The default scene (the README's demo): 1000 ice spheres of 1 mm diameter on
-- a loose lattice fall under gravity into an open box of five planes (floor and
-- four side walls, 12 mm wide) and come to rest.
--
-- Models: Hertz-Mindlin contacts with EPSD2 rolling resistance between ice
-- spheres, with the paper's ice (Theile et al., Table 1: density 917 kg/m^3,
-- Young's modulus 9 GPa, Poisson's ratio 0.3, friction 0.3, restitution 0.2,
-- rolling friction 0.2). No bonds: this is loose granular snow.
--
-- Parameters (firn run scenes/default.lua --set name=value):
--   time     simulated time, s (0.02: 2e5 steps, 2e8 particle-steps, about 20 s
--            at 1e7 particle-steps/s; the spheres have settled by about 0.016 s)
--   dt       time step, s
--   every    output interval of the VTK frames, s
--
-- Prints: result floor_force_over_weight = the vertical force on the floor
-- divided by the weight of all spheres; 1 once the packing has settled and the
-- side walls carry no weight by friction.
-- Writes: out/default/particles.pvd (ParaView) and out/default/default.csv
-- (time_s, kinetic_energy_J, contacts, floor_fz_N: the floor's force z, negative = load).

local p = firn.params { time = 0.02, dt = 1e-7, every = 1e-3 }

local radius = 0.5e-3      -- m
local half_width = 6e-3    -- m: the box is 12 mm wide
local gravity = 9.81       -- m/s^2

local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2, rolling_friction = 0.2 }

local sim = firn.simulation { timestep = p.dt, gravity = { 0, 0, -gravity },
                              contact = "hertz_mindlin", contact_options = { rolling = "epsd" } }

-- 10 x 10 x 10 centres 1.05 mm apart, a little jittered so that the packing
-- does not stay a column stack, starting just above the floor.
local spacing = 1.05e-3
local span = 9 * spacing
sim:lattice { min = { -span / 2, -span / 2, radius + 0.05e-3 },
              max = { span / 2, span / 2, radius + 0.05e-3 + span },
              spacing = spacing, radius = radius, material = ice, jitter = 0.02, seed = 1 }

local floor = sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:plane { name = "wall x-", point = { -half_width, 0, 0 }, normal = { 1, 0, 0 }, material = ice }
sim:plane { name = "wall x+", point = { half_width, 0, 0 }, normal = { -1, 0, 0 }, material = ice }
sim:plane { name = "wall y-", point = { 0, -half_width, 0 }, normal = { 0, 1, 0 }, material = ice }
sim:plane { name = "wall y+", point = { 0, half_width, 0 }, normal = { 0, -1, 0 }, material = ice }

sim:output { every = p.every }
sim:record { file = "default.csv", every = p.every / 10,
             columns = { "time", "kinetic_energy", "contacts",
                         { "floor_fz", function() return floor:force()[3] end, "N" } } }

sim:run { time = p.time }

-- wall:force() is the force the spheres exert on the floor: downward, so negative z.
local weight = sim:particle_count() * ice.density * 4 / 3 * math.pi * radius ^ 3 * gravity
firn.result("floor_force_over_weight", -floor:force()[3] / weight, "-", "1 when settled")
