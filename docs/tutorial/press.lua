-- The tutorial's scene (docs/tutorial.md): a plate pressing a bonded snow block.
-- A toy size, so it runs in seconds: a 6 x 6 x 4 mm block of 1 mm ice spheres
-- packed to 350 kg/m3 and bonded, on a floor; a plate read from a mesh file
-- (resources/meshes/compression_plate.stl, in millimetres) moves down onto it
-- at constant speed.
--
-- Parameters (firn run docs/tutorial/press.lua --set name=value):
--   speed    plate speed, m/s (0.3)
--   travel   how far the plate moves down after touching the block, m (1 mm = 25 % strain)
--   density  target snow density, kg/m3 (350)
--   ratio    bond radius / particle radius (0.2)
--   mesh     the plate's mesh file, and scale: the factor on its coordinates
--            (0.001: the file is in mm)
-- Records out/press/press.csv: time_s, plate_fz_N (force on the plate), plate_z_m (the
-- plate's lower face), bonds_broken. Prints result peak_force (N).
local p = firn.params { speed = 0.3, travel = 1e-3, density = 350, ratio = 0.2, seed = 1,
                        mesh = "resources/meshes/compression_plate.stl", scale = 0.001 }

local size = { 6e-3, 6e-3, 4e-3 }  -- m: the block, x by y by height
local gap = 0.1e-3                  -- m: the plate starts this far above the block

-- Ice as in Theile et al. (Table 1).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2, rolling_friction = 0.3 }
local sim = firn.simulation { timestep = 1e-7, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd" }, expected_speed = p.speed }

-- The snow: spheres packed into the box, then bonded to their neighbours.
local snow = sim:pack { region = firn.box { min = { -size[1] / 2, -size[2] / 2, 0 },
                                            max = { size[1] / 2, size[2] / 2, size[3] } },
                        diameter = 1e-3, density = p.density, material = ice, seed = p.seed }
sim:bond { particles = snow, ratio = p.ratio }

-- The floor, and the plate: the mesh's pressing face is its lower face, at z = 0
-- in the file, so `at` puts that face just above the block.
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
local plate = sim:tool { name = "plate", mesh = p.mesh, scale = p.scale, material = ice,
                         at = { 0, 0, size[3] + gap }, velocity = { 0, 0, -p.speed } }

local duration = (gap + p.travel) / p.speed
sim:output { every = duration / 10 }
sim:record { file = "press.csv", every = duration / 200,
             columns = { "time", "plate.fz", "plate.z", "bonds_broken" } }

-- The force the snow pushes the plate up with is +z; keep its highest value.
local peak = 0
sim:every { interval = duration / 1000, call = function()
  peak = math.max(peak, plate:force()[3])
end }
sim:run { time = duration }

firn.result("peak_force", peak, "N")
firn.result("peak_stress", peak / (size[1] * size[2]) / 1e3, "kPa")  -- over the block's top face
