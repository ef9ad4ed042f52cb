-- sim:pack, firn.box, firn.cylinder and sim:read_packing; run by test_scene_pack.cpp.
-- --set case=... makes it fail on purpose at one of the lines below.
local p = firn.params { density = 400, seed = 3, file = "", case = "good", method = "deposition" }
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3,
                            friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }

local box = firn.box { min = { 0, 0, 0 }, max = { 10e-3, 10e-3, 10e-3 } }
assert(box.kind == "box" and math.abs(box.volume - 1e-6) < 1e-18 and box.max[3] == 10e-3)
local can = firn.cylinder { base = { 0.05, 0, 0 }, radius = 6e-3, height = 8e-3 }
assert(can.kind == "cylinder" and can.radius == 6e-3 and can.height == 8e-3 and can.base[1] == 0.05)
assert(tostring(can):find("firn region: cylinder"))

if p.case == "too_dense" then sim:pack { region = box, diameter = 1e-3, density = 600, material = ice } end
if p.case == "not_a_region" then sim:pack { region = { 0, 0, 0 }, diameter = 1e-3, density = 300, material = ice } end
if p.case == "typo" then sim:pack { region = box, diameter = 1e-3, densty = 300, material = ice } end
if p.case == "flat_box" then firn.box { min = { 0, 0, 0 }, max = { 1e-2, 0, 1e-2 } } end
if p.case == "region_field" then local _ = box.radius end
if p.case == "bad_method" then sim:pack { region = box, diameter = 1e-3, density = 300, material = ice, method = "pour" } end

local snow = sim:pack { region = box, diameter = 1e-3, density = p.density, material = ice, seed = p.seed,
                        method = p.method }
assert(snow.first == 1 and snow.count == sim:particle_count())
assert(snow.deposited == snow.count + snow.removed and snow.target_density == p.density)
assert(sim:particle(1).radius == 0.5e-3)
firn.result("box_count", snow.count, "-")
firn.result("box_density", snow.density, "kg/m^3")
firn.result("box_solid_fraction", snow.solid_fraction, "-")
firn.result("box_coordination", snow.coordination, "-")
firn.result("box_deposited", snow.deposited, "-")

local column = sim:pack { region = can, diameter = 1e-3, density = 300, material = ice, seed = 1, bond_distance = 1.2 }
assert(column.first == snow.count + 1)
firn.result("cylinder_count", column.count, "-")
firn.result("cylinder_density", column.density, "kg/m^3")
firn.result("cylinder_coordination", column.coordination, "-")

if p.file ~= "" then
  local read = sim:read_packing { file = p.file, material = ice }
  assert(read.first == snow.count + column.count + 1)
  firn.result("read_count", read.count, "-")
  firn.result("read_radius", sim:particle(read.first).radius, "m")
end
firn.result("particles", sim:particle_count(), "-")
sim:run { steps = 10 }  -- the packed spheres do not overlap: nothing moves
firn.result("max_speed", sim:max_speed(), "m/s")
-- Spheres of two sizes (settled: the default for several sizes), and the same asked of the
-- deposition (refused).
if p.case == "sizes" or p.case == "sizes_deposition" then
  local method = nil
  if p.case == "sizes_deposition" then method = "deposition" end
  local mix = sim:pack { region = firn.box { min = { 0.1, 0, 0 }, max = { 0.108, 8e-3, 5e-3 } }, material = ice,
                         sizes = { { 1e-3, 0.5 }, { 0.5e-3, 0.5 } }, density = 400, method = method }
  local small = 0
  for k = 0, mix.count - 1 do
    local r = sim:particle(mix.first + k).radius
    assert(r == 0.5e-3 or r == 0.25e-3, "radius " .. r)
    if r == 0.25e-3 then small = small + 1 end
  end
  firn.result("mix_count", mix.count, "-")
  firn.result("mix_small", small, "-")
  firn.result("mix_density", mix.density, "kg/m^3")
end
