-- Direct shear of sintered snow (Theile et al., "Direct shear experiment", Fig. 8-10). A block
-- of bonded ice spheres fills a shear device (resources/meshes/shear_*: a fixed lower box, an
-- upper frame and a lid; the device's own dimensions are not in the paper, see
-- resources/meshes/README.md). The lid compresses the block at constant speed until the normal
-- stress reaches its target (170 kPa), a servo then holds that stress, and after the hold the
-- upper frame and the lid move sideways at constant speed, shearing the block at the top of the
-- lower box. Records normal stress, shear stress, shear displacement and strain, and density over
-- time; prints the peak and the residual shear stress and their ratio to the normal stress.
--
-- Parameters (--set key=value):
--   snow = low | high: the paper's two samples, crushed ice (Table 3)
--     low:  300 kg/m3, block 30 x 30 x 27 mm, 25 h sintering
--     high: 500 kg/m3, block 30 x 10 x 33 mm, 3 h sintering
--   fidelity = smoke | fast | paper
--     paper: the paper's block and device, 50 mm/s, a 0.5 s hold (hours)
--     fast:  the block and device scaled by 1/2 (1 mm spheres kept), 0.25 m/s, a 5 ms hold
--     smoke: scaled by 1/4, 1 m/s, a 1 ms hold (seconds; the test suite)
--     All shear to 20 % of the block length (the paper does not say how far it sheared);
--     stresses are forces over the block's full footprint (not the shrinking overlap).
--     fast and smoke change only the size and the speeds (faster loading: more inertia), and
--     for the high sample the density when the thin scaled box cannot be packed to 500 kg/m3
--     (it prints a note with the density used);
--     material, bonds and the target stress stay the paper's (Tables 1 and 2); fast and smoke
--     take the step as 0.5 x the critical one (the paper's Eb = 90 GPa bonds limit it: 9.0e-8 s
--     for the high sample, 6.4e-8 s for the low), paper keeps the paper's 1e-7 s (0.56 and 0.74 x).
--   packing = auto | deposition | settling: sim:pack's method; auto: deposition for the low
--     sample, settling for the high one (deposition reaches only 467 kg/m3 in the fast box,
--     settling 545; the paper's packings start from 570 kg/m3, which needs settling)
--   stress = 170e3: normal stress held (Pa)
--   speed = 0, hold = 0: the lid's and the frame's speed (m/s) and the hold (s) instead of the
--             fidelity's (0: the fidelity's); e.g. the paper's block at the fast speeds:
--             --set fidelity=paper --set speed=0.25 --set hold=0.005
--   rolling = 0.2: rolling friction (the paper ran 0.2 and 0.3)
--   ratio = 0: bond ratio; 0 takes firn.snow.crushed_ice's sintering law (0.23 at 25 h, 0.15 at 3 h)
--   seed = 1: packing seed
--   For the speed-accuracy trade (docs/speed-accuracy.md), off the paper's setup:
--   dt = 0: if > 0, the time step (s); fraction = 0: if > 0, the step as this fraction of the
--   critical step (Rayleigh, contact and bonds; it follows soften and ratio); 0 and 0: the
--   fidelity's; unsafe = false: allow a step above critical
--   soften = 1: divide the ice's Young's modulus and the bonds' stiffness by this (E / 10, / 100, ...)
--   stiffness = 0: if > 0, every bond's normal stiffness per area kn (N/m^3) instead of the paper's
--             Eb / L (90 GPa over the bond's length, about 9e13; 9e10 was the reading used here
--             before, docs/validation.md); relaxation = 0: the bonds' relaxation time (s; sim:bond's
--             relaxation_time; the paper's code: 2e-5 s); compression_breaks = false: sim:bond's
--   law = hertz_mindlin | linear_spring_dashpot: the contact law
--   diameter = 1e-3: sphere diameter (m; the same box with fewer, larger spheres: coarse-grained
--             snow, docs/model.md)
--   sample_scale = 1: a factor on the block and the device (the speeds and the hold stay): with
--             diameter = s x 1 mm and sample_scale = s, the same block in grains, s times larger
--             (the snow of a real-size scene measured at its own grain size, docs/applications.md)
--   density = 0: the block's snow density (kg/m3; 0: the sample's, 300 low, 500 high)
--   bonded = true: false leaves the block unbonded (loose grains of the same packing)
-- Prints: results peak_shear_stress, residual_shear_stress (kPa), friction_ratio (-), density_at_shear,
--   plane_normal_stress (kPa: the lid's stress plus the weight of the snow above the shear plane, which
--   matters when the block is large and the stress low).
local p = firn.params { fidelity = "smoke", snow = "low", stress = 170e3, rolling = 0.2, ratio = 0.0, seed = 1,
                        dt = 0.0, fraction = 0.0, soften = 1.0, law = "hertz_mindlin", unsafe = false,
                        packing = "auto", stiffness = 0.0, speed = 0.0, hold = 0.0, relaxation = 0.0,
                        compression_breaks = false, diameter = 1e-3, sample_scale = 1.0,
                        density = 0.0, bonded = true }
local timestep = require "lib.timestep"
local fidelity = require "lib.fidelity"
local packing = require "lib.packing"

local samples = {
  low = { x = 0.030, y = 0.030, z = 0.027, density = 300, hours = 25, packing = "deposition" },
  high = { x = 0.030, y = 0.010, z = 0.033, density = 500, hours = 3, packing = "settling" },
}
local sample = samples[p.snow]
if not sample then error("snow must be low or high, got '" .. p.snow .. "'") end
fidelity.positive(p, { "sample_scale" })
if p.density < 0 then error("density must be >= 0 (0: the sample's), got " .. p.density) end
if p.density > 0 then sample.density = p.density end
local method = p.packing == "auto" and sample.packing or p.packing
if method ~= "deposition" and method ~= "settling" then
  error("packing must be auto, deposition or settling, got '" .. p.packing .. "'")
end
local levels = {
  smoke = { scale = 0.25, speed = 1.0, hold = 1e-3, fraction = 0.5 },
  fast = { scale = 0.5, speed = 0.25, hold = 5e-3, fraction = 0.5 },
  paper = { scale = 1.0, speed = 0.05, hold = 0.5, dt = 1e-7 },
}
local level = fidelity.choose(p, levels, { "speed", "hold" })

local snow = firn.snow.crushed_ice { sintering_hours = sample.hours, density = sample.density,
                                     rolling_friction = p.rolling }
local ratio = p.ratio > 0 and p.ratio or snow.bond_ratio
local s = level.scale * p.sample_scale
local lx, ly, lz = sample.x * s, sample.y * s, sample.z * s
local area = lx * ly
-- Shear to 20 % of the block length: past the peak, while the frame still covers most of the box.
level.shear = 0.2 * lx

-- The paper's Table 1.
local ice = firn.material { name = "ice", density = 917, young = 9e9 / p.soften, poisson = 0.3, friction = 0.3,
                            restitution = 0.2, rolling_friction = snow.rolling_friction }
local step = timestep(p, level)
local sim = firn.simulation { timestep = step.timestep, timestep_fraction = step.timestep_fraction,
                              gravity = {0, 0, -9.81}, contact = p.law, unsafe_timestep = p.unsafe,
                              contact_options = { rolling = "epsd" }, expected_speed = level.speed }
local region = firn.box { min = {-lx / 2, -ly / 2, 0}, max = {lx / 2, ly / 2, lz} }
-- A thin box (the high sample scaled down is 2.5 or 5 mm wide) may stay below 500 kg/m3: take what
-- it reaches, and say so.
local block = packing.pack_or_densest(sim, { region = region, diameter = p.diameter, density = sample.density,
                                             material = ice, seed = p.seed, method = method },
                                      ("in this %s-fidelity box by %s"):format(p.fidelity, method))
-- The paper's bonds (Table 1: Eb = 90 GPa, 2 MPa strengths: sim:bond's defaults).
if p.bonded then sim:bond { particles = block, distance = 1.1, ratio = ratio, young = p.stiffness == 0 and 9e10 / p.soften or nil,
           stiffness = p.stiffness > 0 and p.stiffness / p.soften or nil, relaxation_time = p.relaxation,
           compression_breaks = p.compression_breaks } end

local device = "../resources/meshes/shear_" .. p.snow .. "_"
local lower = sim:tool { mesh = device .. "lower.obj", scale = 1e-3 * s, material = ice, name = "lower" }
local frame = sim:tool { mesh = device .. "upper.obj", scale = 1e-3 * s, material = ice, name = "frame" }
local lid = sim:tool { mesh = device .. "lid.obj", scale = 1e-3 * s, material = ice, name = "lid",
                       velocity = {0, 0, -level.speed} }
print(("direct shear: %s density, block %.4g x %.4g x %.4g mm, %d spheres (%s, %.0f kg/m3), bond ratio %.3g, %s fidelity")
  :format(p.snow, lx * 1e3, ly * 1e3, lz * 1e3, block.count, method, block.density, ratio, p.fidelity))

local mass = block.count * 917 * 4 / 3 * math.pi * (p.diameter / 2) ^ 3
local lid_start = lid:position()[3]
local frame_start = frame:position()[1]
local function normal_stress() return lid:force()[3] / area end
local function shear_stress() return -(frame:force()[1] + lid:force()[1]) / area end
local function displacement() return frame:position()[1] - frame_start end
local function height() return lz - (lid_start - lid:position()[3]) end

-- Phases: "compress" at constant speed until the target stress, "hold" under the servo, "shear".
local phase, phase_start = "compress", 0
local servo = { axis = {0, 0, -1}, stress = p.stress, area = area, max_speed = level.speed }
local shear_samples = {}
local peak, density_at_shear, height_at_shear = 0, 0, 0
sim:every { interval = 2e-6, call = function()
  local t = sim:time()
  if phase == "compress" and normal_stress() >= p.stress then
    phase, phase_start = "hold", t
    lid:move { servo = servo }
  elseif phase == "hold" and t - phase_start >= level.hold then
    phase, phase_start = "shear", t
    height_at_shear = height()
    density_at_shear = mass / (area * height_at_shear)
    frame:move { velocity = {level.speed, 0, 0} }
    lid:move { servo = servo, velocity = {level.speed, 0, 0} }
  elseif phase == "shear" then
    local tau = shear_stress()
    peak = math.max(peak, tau)
    shear_samples[#shear_samples + 1] = { displacement(), tau, normal_stress() }
  end
end }

local expected_duration = 0.6 * lz / level.speed + level.hold + level.shear / level.speed
sim:output { every = expected_duration / 20 }
sim:record { every = expected_duration / 400,
             columns = { "time", { "phase", function() return phase == "compress" and 0 or phase == "hold" and 1 or 2 end },
                         { "normal_stress_Pa", function() return sim:time() > 0 and lid:force()[3] / area or 0 end },
                         { "shear_stress_Pa", shear_stress }, { "shear_displacement_m", displacement },
                         { "shear_strain", function() return displacement() / height() end },
                         { "density", function() return mass / (area * height()) end, "kg/m^3" },
                         "bonds_intact", "bonds_broken" } }

-- Compression: at most down to 30 % of the height (the low-density snow densifies about 2x).
local guard = 0
while phase ~= "shear" do
  local before = sim:step_count()
  sim:run { time = 0.05 * lz / level.speed }
  if sim:step_count() == before then break end  -- firn check steps nothing: the stages cannot be followed
  guard = guard + 1
  if guard > 40 then error("the normal stress never reached " .. p.stress .. " Pa") end
end
sim:run { time = level.shear / level.speed - (sim:time() - phase_start) }

-- Residual: the last 30 % of the shear displacement.
local tau_sum, sigma_sum, n = 0, 0, 0
for _, sample_row in ipairs(shear_samples) do
  if sample_row[1] >= 0.7 * level.shear then
    tau_sum, sigma_sum, n = tau_sum + sample_row[2], sigma_sum + sample_row[3], n + 1
  end
end
local residual = n > 0 and tau_sum / n or 0 / 0
firn.result("peak_shear_stress", peak / 1e3, "kPa",
            p.snow == "high" and "a clear peak, then a drop (Fig. 10)" or "no peak: ideal plastic with stick-slip (Fig. 9)")
firn.result("residual_shear_stress", residual / 1e3, "kPa", "about 90 kPa at 170 kPa normal stress, both densities")
firn.result("friction_ratio", residual / (sigma_sum / math.max(n, 1)), "-", "0.53 (28 degrees)")
firn.result("density_at_shear", density_at_shear, "kg/m3",
            p.snow == "low" and "about 600 at 300 kPa (Fig. 8)" or "hardly compressed (Fig. 8)")
-- The shear plane is the lower box's top, at half the block's first height; above it lies the snow
-- between it and the lid.
firn.result("plane_normal_stress", (sigma_sum / math.max(n, 1) + density_at_shear * 9.81 * (height_at_shear - lz / 2)) / 1e3,
            "kPa", "the lid's stress plus the weight above the shear plane")
