-- Overlaps where particles are added are refused, naming them (firn.simulation's start_overlap):
-- p.case = "pair": two spheres 5 % of a radius into each other at the start; "wall": a sphere
-- behind the floor (its normal the wrong way); "later": a sphere dropped into another between
-- two runs; "tool": a meshed plate through a sphere's centre. --set allow=0.1 lets the 5 % pair start.
local p = firn.params { case = "pair", allow = 0.01 }
local ice = firn.material { density = 917, young = 1e8, poisson = 0.3, friction = 0.3, restitution = 0.5 }
local sim = firn.simulation { timestep = 1e-6, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              start_overlap = p.allow }
local r = 5e-4
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, p.case == "wall" and -1 or 1 }, material = ice }
sim:particles { positions = { { 0, 0, 2e-3 } }, radius = r, material = ice }
if p.case == "pair" then
  sim:particles { positions = { { 2 * r - 0.05 * r, 0, 2e-3 } }, radius = r, material = ice }
end
if p.case == "tool" then
  sim:tool { mesh = "../data/meshes/plate.obj", scale = 0.05, at = { 0, 0, 2e-3 }, material = ice, name = "plate" }
end
sim:run { steps = 10 }
if p.case == "later" then
  sim:particles { positions = { { 0.5 * r, 0, sim:particle(1).position[3] } }, radius = r, material = ice }
  sim:run { steps = 10 }
end
firn.result("particles", sim:particle_count(), "-")
