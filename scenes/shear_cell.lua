-- A periodic shear cell: the shear strength of a snow at any grain size and a low normal stress,
-- without a shear box's walls. A layer of snow, periodic along x and y, lies between two toothed
-- plates (resources/meshes/toothed_plate.obj, one tooth per grain: they grip the snow instead of
-- letting it slide). The upper plate presses the layer to the normal stress (a servo), holds it, then
-- moves along +x under the same servo and shears the whole layer. Records the shear and normal stress
-- against the shear displacement; prints the peak shear stress (of the curve smoothed over 5 % of the
-- displacement) and the residual one (the mean over the last 30 %), the normal stress on the layer's
-- middle (the plate's stress plus the weight of the upper half) and their ratios.
-- What it is for: the friction angle and cohesion of the snow of a real-size scene (scenes/blade.lua)
-- at that scene's grain size and stress level, the inputs of the earth-moving references
-- (docs/applications.md): a sweep over `stress`, and scripts/fit_mohr_coulomb.py. The paper's own
-- direct shear (scenes/direct_shear.lua) is a box of walls; at 15 coarse grains across, grains caught
-- between its frame and its lower box set the force (docs/applications.md).
--
-- Parameters (--set key=value):
--   snow = sintered | loose: bonded rounded snow (firn.snow.rounded, `hours` of sintering) or unbonded
--   hours = 1: sintering time (h)
--   density = 0: snow density, kg/m3 (0: 400 sintered, 540 loose)
--   diameter = 0.02: grain diameter, m
--   length = 12, width = 6, height = 12: the layer's period along x and y and its height, in grains
--     (length a whole number: the plates' teeth must fit the period)
--   stress = 2000: normal stress held by the upper plate, Pa
--   speed = 0.1: shear speed, m/s
--   shear = 1: shear displacement over the layer's height
--   friction = 0.3: friction of the ice spheres and the plates; rolling = 0: rolling friction (0: the snow's)
--   hold = 0.05: the hold at the normal stress before the shear, s
--   seed = 1: packing seed
--   every = 0: VTK frame interval, s (0: 20 frames)
-- Prints: results peak_shear_stress, residual_shear_stress, normal_stress (kPa: the mean over the
--   residual window, at the layer's middle), peak_ratio and residual_ratio (shear over normal stress),
--   density, bonds_broken.
-- Steps: 0.05 s of settling into the teeth (then the bonds form), the approach at a quarter of
--   `speed`, the hold, the shear.
-- Writes: shear_cell.csv (time_s, phase: 0 compress, 1 hold, 2 shear, displacement_m, normal_stress_Pa,
--   shear_stress_Pa, height_m, bonds), particles.pvd, bonds.pvd (sintered), tool_lid.pvd, tool_base.pvd.
local p = firn.params { snow = "sintered", hours = 1.0, density = 0.0, diameter = 0.02, length = 12, width = 6,
                        height = 12, stress = 2000.0, speed = 0.1, shear = 1.0, friction = 0.3, rolling = 0.0,
                        hold = 0.05, seed = 1, every = 0.0 }
local fidelity = require "lib.fidelity"
fidelity.positive(p, { "hours", "diameter", "stress", "speed", "shear", "friction", "hold" },
                  { hours = "h", diameter = "m", stress = "Pa", speed = "m/s", hold = "s" })
if p.snow ~= "sintered" and p.snow ~= "loose" then error("snow must be sintered or loose, got '" .. p.snow .. "'") end
if p.length < 4 or p.width < 4 or p.height < 4 then
  error(("the layer must be 4 grains or more along each side, got length %g, width %g, height %g"):format(
    p.length, p.width, p.height))
end
if p.shear > 2 then error("shear must be at most 2 (the plates are 150 grains long), got " .. p.shear) end

local D = p.diameter
local snow = firn.snow.rounded { sintering_hours = p.hours, grain_diameter = D }
local sintered = p.snow == "sintered"
local density = p.density > 0 and p.density or (sintered and 400 or 540)
local rolling = p.rolling > 0 and p.rolling or snow.rolling_friction
local lx, ly, lz = p.length * D, p.width * D, p.height * D
local area = lx * ly
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = p.friction,
                            restitution = 0.2, rolling_friction = rolling }
local function simulation()
  return firn.simulation {
    timestep_fraction = 0.5, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
    contact_options = { rolling = "epsd" }, expected_speed = 2 * p.speed,
    domain = { min = { -lx / 2, -ly / 2, -lz }, max = { lx / 2, ly / 2, 3 * lz }, x = "periodic", y = "periodic" } }
end
-- The plates' teeth: pitch one grain (the mesh is made for 20 mm), tips at the layer's faces.
local plate_scale = 0.001 * D / 0.02
local function base(s)
  s:tool { mesh = "../resources/meshes/toothed_plate.obj", scale = plate_scale, material = ice, name = "base" }
end
-- The packing lies on a flat floor at the teeth's tips: it settles into the teeth under its weight
-- first, unbonded, in a simulation of its own (so that the bonded one takes its step from the bonds),
-- and sinters where it came to rest. The measured simulation is made first: its output goes to the
-- output folder itself (the settling writes none).
local sim = simulation()
local settling = simulation()
local packed = settling:pack { region = firn.box { min = { -lx / 2, -ly / 2, 0 }, max = { lx / 2, ly / 2, lz } },
                               diameter = D, density = density, material = ice, seed = p.seed, method = "settling" }
base(settling)
settling:run { time = 0.05 }
local positions = {}
for i = packed.first, packed.first + packed.count - 1 do positions[#positions + 1] = settling:particle(i).position end

local layer = sim:particles { positions = positions, radius = D / 2, material = ice }
if sintered then sim:bond { particles = layer, distance = 1.1, ratio = snow.bond_ratio } end
base(sim)
local lid = sim:tool { mesh = "../resources/meshes/toothed_plate.obj", scale = plate_scale, rotate = { math.pi, 0, 0 },
                       at = { 0, 0, lz }, material = ice, name = "lid" }
local lid_start = lid:position()
local mass = layer.count * 917 * math.pi / 6 * D ^ 3
local half_weight = 0.5 * mass * 9.81 / area          -- the upper half's weight per area, Pa
local function normal_stress() return lid:force()[3] / area + half_weight end
local function shear_stress() return -lid:force()[1] / area end
local function displacement() return lid:position()[1] - lid_start[1] end
local function height() return lid:position()[3] end

local shear_distance = p.shear * lz
local servo = { axis = { 0, 0, -1 }, stress = p.stress, area = area, max_speed = p.speed }
-- The approach at a quarter of the shear speed: a lid that hits the layer fast overshoots the stress.
lid:move { servo = { axis = { 0, 0, -1 }, stress = p.stress, area = area, max_speed = 0.25 * p.speed } }
print(("shear cell: %s snow, %.0f kg/m3, %d grains of %.3g m, layer %.3g x %.3g x %.3g m, %.0f Pa, %g m/s")
  :format(p.snow, packed.density, layer.count, D, lx, ly, lz, p.stress, p.speed))

local phase, phase_start = "compress", 0
local samples = {}
local sample_interval = shear_distance / p.speed / 1000
sim:every { interval = sample_interval, call = function()
  local t = sim:time()
  if phase == "compress" and lid:force()[3] / area >= p.stress then
    phase, phase_start = "hold", t
  elseif phase == "hold" and t - phase_start >= p.hold then
    phase, phase_start = "shear", t
    lid:move { servo = servo, velocity = { p.speed, 0, 0 } }
  elseif phase == "shear" then
    samples[#samples + 1] = { displacement(), shear_stress(), normal_stress() }
  end
end }

local expected = 0.05 * lz / p.speed + p.hold + shear_distance / p.speed
sim:output { every = p.every > 0 and p.every or expected / 20 }
sim:record { every = expected / 400,
             columns = { "time", { "phase", function() return phase == "compress" and 0 or phase == "hold" and 1 or 2 end },
                         { "displacement", displacement, "m" }, { "normal_stress", normal_stress, "Pa" },
                         { "shear_stress", shear_stress, "Pa" }, { "height", height, "m" },
                         "bonds_intact", "bonds_broken" } }
local guard = 0
while phase ~= "shear" do
  local before = sim:step_count()
  sim:run { time = 0.05 * lz / p.speed }
  if sim:step_count() == before then break end  -- firn check steps nothing: the stages cannot be followed
  guard = guard + 1
  if guard > 80 then error(("the normal stress never reached %g Pa (the layer is %.3g m high)"):format(p.stress, lz)) end
end
sim:run { time = shear_distance / p.speed - (sim:time() - phase_start) }

-- Peak: of the curve smoothed over 5 % of the displacement (the raw samples jump by their own size
-- at a few kPa); residual: the mean over the last 30 %.
local window = math.max(1, math.floor(#samples * 0.025))
local peak, peak_sigma = -math.huge, 0
for i = 1, #samples do
  local tau, sigma, n = 0, 0, 0
  for j = math.max(1, i - window), math.min(#samples, i + window) do
    tau, sigma, n = tau + samples[j][2], sigma + samples[j][3], n + 1
  end
  if tau / n > peak then peak, peak_sigma = tau / n, sigma / n end
end
local tau_sum, sigma_sum, n = 0, 0, 0
for _, s in ipairs(samples) do
  if s[1] >= 0.7 * shear_distance then tau_sum, sigma_sum, n = tau_sum + s[2], sigma_sum + s[3], n + 1 end
end
local residual, sigma = tau_sum / math.max(n, 1), sigma_sum / math.max(n, 1)
firn.result("peak_shear_stress", peak / 1e3, "kPa", ("at a normal stress of %.3g kPa"):format(peak_sigma / 1e3))
firn.result("residual_shear_stress", residual / 1e3, "kPa", "the mean over the last 30 % of the displacement")
firn.result("normal_stress", sigma / 1e3, "kPa", ("the plate's %.3g kPa plus the upper half's weight %.3g kPa"):format(
  (sigma - half_weight) / 1e3, half_weight / 1e3))
firn.result("peak_normal_stress", peak_sigma / 1e3, "kPa", "the normal stress at the peak")
firn.result("peak_ratio", peak / peak_sigma, "-", "")
firn.result("residual_ratio", residual / sigma, "-", "ice on ice 0.3; granular snow about 0.5-0.7")
firn.result("density", packed.density, "kg/m3", tostring(density))
