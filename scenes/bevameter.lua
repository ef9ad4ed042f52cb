-- A virtual bevameter: a flat plate pressed at constant speed into a layer of snow on a road, the
-- test that gives Bekker's pressure-sinkage law p = (k_c / b + k_phi) z^n of a terrain (Bekker 1969;
-- Wong, "Theory of Ground Vehicles", ch. 2). The plate is a strip of width `plate` along x that spans a
-- periodic strip along y (an infinitely long rectangular plate, the case Bekker's b, the smaller
-- dimension, describes), pressed into coarse-grained snow (docs/model.md, "Coarse-grained snow") as
-- scenes/blade.lua pushes. Records the pressure against the sinkage; prints the pressure at three
-- sinkages and the exponent n and modulus K = k_c / b + k_phi of p = K z^n fitted over the record.
-- Two or more plate widths give k_c and k_phi: scripts/fit_bekker.py (docs/applications.md).
--
-- Parameters (--set key=value):
--   snow = sintered | loose: bonded rounded snow (firn.snow.rounded, `hours` of sintering) or unbonded
--   hours = 1: sintering time (h)
--   density = 0: snow density, kg/m3 (0: 400 sintered, 540 loose, as scenes/blade.lua)
--   diameter = 0.02: grain diameter, m
--   depth = 0.2: the layer's depth, m
--   plate = 0.1: the plate's width b along x, m (5 grains or more; it must span the strip: b >= width / 1.4)
--   width = 0.12: the strip's width along y (the period), m
--   sinkage = 0.1: how far the plate is pressed in, m (below the layer's depth)
--   speed = 0.05: the plate's speed, m/s (a bevameter's 2.5-5 cm/s; faster, the stiff bonded layer's
--             inertia adds its rho c v to the pressure)
--   seed = 1: packing seed
--   every = 0: VTK frame interval, s (0: 20 frames)
-- Prints: results pressure_at_2cm, pressure_at_5cm, pressure_at_end (kPa), bekker_n (-), bekker_k
--   (kN/m^(n+2): K of p = K z^n, z in m, p in kPa, fitted over 20-100 % of the sinkage), plate_width (m).
-- Writes: bevameter.csv (time_s, sinkage_m, plate_fz_N: the mean force over the row's interval, so
--   plate_fz_N / (plate x width) is the pressure; bonds), particles.pvd, bonds.pvd (sintered), tool_plate.pvd.
local p = firn.params { snow = "sintered", hours = 1.0, density = 0.0, diameter = 0.02, depth = 0.2, plate = 0.1,
                        width = 0.12, sinkage = 0.1, speed = 0.05, seed = 1, every = 0.0 }
local fidelity = require "lib.fidelity"
fidelity.positive(p, { "hours", "diameter", "depth", "plate", "width", "sinkage", "speed" },
                  { hours = "h", diameter = "m", depth = "m", plate = "m", width = "m", sinkage = "m", speed = "m/s" })
if p.snow ~= "sintered" and p.snow ~= "loose" then error("snow must be sintered or loose, got '" .. p.snow .. "'") end
local D, b = p.diameter, p.plate
if b < 5 * D then
  error(("the plate is %.3g m wide, %.1f grains of %.3g m: it must be 5 grains wide or more"):format(b, b / D, D))
end
if p.width < 4 * D then
  error(("the strip is %.3g m wide, %.1f grains of %.3g m: it must be 4 grains wide or more"):format(p.width, p.width / D, D))
end
if 1.4 * b < p.width then
  error(("the plate (%.3g m wide, so %.3g m long: the mesh is 1.5 times as long as wide) must span the %.3g m strip: "
         .. "make it %.3g m wide or more, or the strip narrower"):format(b, 1.5 * b, p.width, p.width / 1.4))
end
if p.depth < 5 * D then error(("the layer must be 5 grains deep or more, got %.1f"):format(p.depth / D)) end
if p.sinkage >= p.depth then error(("sinkage %.3g m must be below the layer's depth %.3g m"):format(p.sinkage, p.depth)) end

local snow = firn.snow.rounded { sintering_hours = p.hours, grain_diameter = D }
local sintered = p.snow == "sintered"
local density = p.density > 0 and p.density or (sintered and 400 or 540)
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3,
                            restitution = 0.2, rolling_friction = snow.rolling_friction }
-- The layer reaches 1.5 depths and one plate width beyond each edge: the failure under a strip
-- footing spreads about one to two widths sideways, and the road below limits it.
local half = b / 2 + 1.5 * p.depth + b
local sim = firn.simulation {
  timestep_fraction = 0.5, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin", contact_options = { rolling = "epsd" },
  expected_speed = 2 * p.speed,
  domain = { min = { -half - 1, -p.width / 2, -1 }, max = { half + 1, p.width / 2, 3 }, y = "periodic" } }
local layer = sim:pack { region = firn.box { min = { -half, -p.width / 2, 0 }, max = { half, p.width / 2, p.depth } },
                         diameter = D, density = density, material = ice, seed = p.seed, method = "settling" }
if sintered then sim:bond { particles = layer, distance = 1.1, ratio = snow.bond_ratio } end
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice, name = "road" }
sim:plane { point = { -half, 0, 0 }, normal = { 1, 0, 0 }, material = ice, name = "end x-" }
sim:plane { point = { half, 0, 0 }, normal = { -1, 0, 0 }, material = ice, name = "end x+" }

-- resources/meshes/flat_blade.stl laid flat: turned 90 deg about y its face looks down (-z) and its
-- 400 mm side runs along x; scaled so that side is the plate's width b.
local gap = 0.1 * D
local plate = sim:tool { mesh = "../resources/meshes/flat_blade.stl", scale = 0.001 * b / 0.4, rotate = { 0, math.pi / 2, 0 },
                         at = { -b / 2, 0, p.depth + gap }, material = ice, name = "plate",
                         velocity = { 0, 0, -p.speed } }
local area = b * p.width
local function sinkage() return p.depth - plate:position()[3] end
print(("bevameter: %s snow, %.0f kg/m3, grains %.3g m, layer %.3g m deep, plate %.3g m (%.1f grains) across a %.3g m strip")
  :format(p.snow, layer.density, D, p.depth, b, b / D, p.width))

local duration = (p.sinkage + gap) / p.speed
local samples = {}
-- The pressure of each sample is the mean over its interval (plate:mean_force, this callback its only
-- caller): one step's force jumps as single grains touch and let go.
sim:every { interval = duration / 1000, call = function()
  local z, f = sinkage(), plate:mean_force()
  if z > 0 then samples[#samples + 1] = { z, f[3] / area } end
end }
sim:output { every = p.every > 0 and p.every or duration / 20 }
sim:record { every = duration / 400, columns = { "time", { "sinkage", sinkage, "m" }, "plate.fz", "bonds_intact",
                                                  "bonds_broken" } }
sim:run { time = duration }

-- The mean pressure over +-0.5 cm of a sinkage, and the least-squares fit of ln p = ln K + n ln z over
-- 20-100 % of the sinkage (the first contact, a few grains touched, is left out).
local function pressure_near(z)
  local sum, n = 0, 0
  for _, s in ipairs(samples) do
    if math.abs(s[1] - z) <= 0.005 then sum, n = sum + s[2], n + 1 end
  end
  return n > 0 and sum / n or 0 / 0
end
local xs, ys = {}, {}
for _, s in ipairs(samples) do
  if s[1] >= 0.2 * p.sinkage and s[2] > 0 then xs[#xs + 1], ys[#ys + 1] = math.log(s[1]), math.log(s[2] / 1e3) end
end
local n_fit, k_fit = 0 / 0, 0 / 0
if #xs >= 3 then
  local mx, my = 0, 0
  for i = 1, #xs do mx, my = mx + xs[i], my + ys[i] end
  mx, my = mx / #xs, my / #xs
  local sxx, sxy = 0, 0
  for i = 1, #xs do sxx, sxy = sxx + (xs[i] - mx) ^ 2, sxy + (xs[i] - mx) * (ys[i] - my) end
  n_fit = sxy / sxx
  k_fit = math.exp(my - n_fit * mx)
end
-- A sinkage the plate does not reach gives no pressure (NaN, said so).
firn.result("pressure_at_2cm", pressure_near(0.02) / 1e3, "kPa", "", p.sinkage < 0.025)
firn.result("pressure_at_5cm", pressure_near(0.05) / 1e3, "kPa", "", p.sinkage < 0.055)
firn.result("pressure_at_end", pressure_near(p.sinkage - 0.005) / 1e3, "kPa", ("at %.3g m"):format(p.sinkage - 0.005))
firn.result("bekker_n", n_fit, "-", "snow (U.S.) 1.6, (Sweden) 1.44: Wong, Table 2.3")
firn.result("bekker_k", k_fit, "kN/m^(n+2)", ("k_c / b + k_phi; snow (U.S.): 4.37 / %.3g + 196.72 = %.0f"):format(
  b, 4.37 / b + 196.72))
firn.result("plate_width", b, "m", ("%.1f grains"):format(b / D))
firn.result("density", layer.density, "kg/m3", tostring(density))
