-- Built-in insertion from a scene (sim:insert). p.case:
--   "pour": 1 mm spheres poured at 2 g/s into a walled box, 150 in all; prints what was inserted
--   "both": rate and mass_rate given together (refused)
--   "small": a region too small for one event's spheres (refused, with the numbers)
local p = firn.params { case = "pour" }
local ice = firn.material { density = 917, young = 1e7, poisson = 0.3, friction = 0.3, restitution = 0.3 }
local sim = firn.simulation { timestep = 5e-6, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
for _, side in ipairs { { 1, 0 }, { -1, 0 }, { 0, 1 }, { 0, -1 } } do
  sim:plane { point = { -6e-3 * side[1], -6e-3 * side[2], 0 }, normal = { side[1], side[2], 0 }, material = ice }
end
local region = firn.box { min = { -4e-3, -4e-3, 15e-3 }, max = { 4e-3, 4e-3, 19e-3 } }
if p.case == "small" then region = firn.box { min = { 0, 0, 15e-3 }, max = { 2e-3, 2e-3, 17e-3 } } end
local hopper = sim:insert { name = "hopper", region = region, mass_rate = 2e-3, diameter = 1e-3, material = ice,
                            velocity = { 0, 0, -0.5 }, count = 150, seed = 4,
                            rate = p.case == "both" and 1000 or nil }
sim:record { file = "pour.csv", every = 0.01, columns = { "time", "particles" } }
sim:run { time = 0.1 }
firn.result("inserted", hopper:inserted(), "-", "150 asked for; 2 g/s of 0.48 mg spheres is 4165 a second")
firn.result("particles", sim:particle_count(), "-")
