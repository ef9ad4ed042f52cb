-- The domain and sinks from a scene (firn.simulation's domain, sim:sink). p.case:
--   "strip": bonded spheres in a strip periodic across x and y fall through a domain floor
--            that removes them (z min) and into a sink under one side; prints what was removed
--   "outside": a sphere added above the domain's top face (remove): refused, naming it
--   "narrow": a periodic axis narrower than three reaches of the neighbour search
--   "across": a plane wall facing across a periodic axis
--   "one_face": x periodic on its lower face only (not a choice)
--   "pack": a snow layer packed periodic across x and y (sim:pack spanning the period), bonded
--            across the faces too; prints its bonds per particle
local p = firn.params { case = "strip" }
local ice = firn.material { density = 917, young = 1e8, poisson = 0.3, friction = 0.3, restitution = 0.3 }
local width = { strip = 6.3e-3, outside = 6.3e-3, narrow = 2.5e-3, across = 6.3e-3, one_face = 6.3e-3, pack = 6.3e-3 }
local x_faces = p.case == "one_face" and "periodic/open" or "periodic"
local sim = firn.simulation { timestep = 5e-7, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              domain = { min = { 0, 0, 0 }, max = { width[p.case], 6.3e-3, 20e-3 },
                                         x = x_faces, y = "periodic", z = "remove" } }
local r = 0.5e-3
if p.case == "pack" then
  local layer = sim:pack { region = firn.box { min = { 0, 0, 0.1e-3 }, max = { width.pack, 6.3e-3, 4e-3 } },
                           diameter = 2 * r, density = 400, material = ice, method = "settling", seed = 3 }
  local made = sim:bond { particles = layer, ratio = 0.2, young = 1e8 }
  firn.result("bonds_per_particle", 2 * made / layer.count, "-")
  return
end
local column = sim:lattice { min = { 0.6e-3, 0.6e-3, 2e-3 }, max = { 5.9e-3, 5.9e-3, 7e-3 }, spacing = 1.05e-3,
                             radius = r, material = ice, jitter = 0.02, seed = 2, velocity = { 0.05, 0.02, -0.2 } }
if p.case == "outside" then
  sim:particles { positions = { { 3e-3, 3e-3, 21e-3 } }, radius = r, material = ice }
end
if p.case == "across" then
  sim:plane { name = "side", point = { 0, 0, 0 }, normal = { 1, 0, 0 }, material = ice }
end
sim:bond { particles = column, ratio = 0.2, young = 1e8, strength = 5e4, shear_strength = 5e4 }
local pit = sim:sink { name = "pit", region = firn.box { min = { -1, 3.15e-3, -1 }, max = { 1, 1, 1.2e-3 } } }
sim:record { file = "drain.csv", every = 2e-3, columns = { "time", "particles", "removed", "bonds_intact" } }
sim:output { every = 5e-3 }
sim:run { time = 0.02 }
firn.result("particles", sim:particle_count(), "-")
firn.result("removed", sim:removed(), "-")
firn.result("removed_by_pit", pit:removed(), "-")
