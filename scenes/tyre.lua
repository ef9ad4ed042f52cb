-- A driven tyre on snow: the lugged tyre (resources/meshes/tyre.obj, 600 mm over the lugs, 200 mm
-- wide, 20 lugs 10 mm high) on a layer of sintered snow (bonded 1 mm ice spheres) lying on a rigid
-- floor, gravity on. First the tyre is pressed into the snow to a vertical load; then it rolls along
-- +x at speed v while turning about its axle (+y) at omega = v / (R (1 - slip)), the slip ratio
-- being s = 1 - v / (omega R) with R the rolling radius, here the radius over the lugs (0.3 m x the
-- scale k).
-- Records the traction (the x force of the snow on the tyre), the vertical load, the sinkage and
-- the rolling resistance against the travelled distance, and prints their means over the second
-- half of the rolling (the first half builds the rut and the bow wave).
--
-- The vertical load: a servo holds a force along one axis and cannot also turn the tool, so
--   stage "sink" uses the servo (axis -z, target `load`, gain max_speed / load: full speed down to
--   first touch) to press the standing tyre in, and stage "roll" moves the tyre with a velocity
--   function whose x part is v and whose z part is a load servo written in Lua, while
--   angular_velocity turns it. So the load stays near its target and the tyre finds its own
--   sinkage (prescribing the axle height instead would fix the sinkage and leave the load to
--   chance). The Lua servo is a PI controller on the load filtered over 0.2 ms x k (k the scale):
--   vz = -clamp(G e + I, -0.5, 0.5) m/s, e = load - filtered Fz, G = 5 x 0.5 m/s / load,
--   dI/dt = G e / (20 ms x k), I within +-0.5 m/s. Why not the built-in law: a rolling tyre keeps
--   sinking (0.15 m/s at fast fidelity), so a proportional servo lags by vz / G (with
--   G = 0.5 m/s / load it held 72 % of the load), and on the raw, spiky force a higher gain
--   saturates and holds the median instead of the mean (10 x that gain held 69 %).
--
-- Forces and signs (all of the snow on the tyre): traction Fx > 0 pushes the tyre forward (net
--   traction, drawbar pull); load Fz > 0 holds it up; Ty < 0 resists the turning, so the driving
--   torque is T = -Ty. Rolling resistance = T / R - Fx (the gross thrust the torque would give minus
--   the net traction: the terramechanics split; for a towed wheel, T = 0, it is -Fx). Sinkage = how
--   far the lug tips are below the original snow surface (axle height at first touch minus now).
--
-- Geometry (scale k, on top of the mesh's mm -> m factor 0.001): a snow box of depth `depth`,
--   margins beside the tyre of 15 % of its width (at least 1 mm), from 0.7 R behind the start to
--   0.7 R beyond the end of the travel (R = 0.3 k, the radius over the lugs);
--   the floor, and four walls only as high as the layer around it, standing for the snow that goes on
--   beyond the patch (they hold the bonded layer, which would otherwise slide as one slab, and let
--   loose snow spill over them).
--
-- Parameters (--set key=value):
--   fidelity = smoke | fast | paper: what changes is only the size (tyre scale, depth, travel) and
--              the default load (2000 N on the full tyre, scaled by k^2: the same ground pressure);
--              the material and the bonds (Eb = 90 GPa) are the paper's at every level; the step is
--              0.5 x the critical one, which the stiff bonds set (7.3e-8 s at ratio 0.2; the paper: 1e-7 s).
--     paper: the full tyre (k = 1), 0.15 m of snow, 1 m of travel: a realistic engineering size,
--            about 4e7 spheres and 5.5e6 steps (2e14 particle-steps: years at Firn's present
--            5e6 particle-steps/s on 2 cores; even its packing takes long). It is here as the target.
--     fast:  k = 0.1 (60 mm, 20 mm wide, 1 mm lugs), 6 mm of snow, 20 mm of travel (about 9,000
--            spheres, 180,000 steps of 0.5 x critical: 10-15 minutes on 2 cores).
--     real:  the full tyre (k = 1) in coarse grains of 20 mm (docs/model.md), 0.2 m of settled snow
--            (10 grains), 0.6 m of travel, 5 grains of snow beside the tyre: about 14,000 spheres,
--            333,000 steps: 5.7 min on one thread; its 10 mm lugs are half a grain. Prints Bekker's
--            rigid wheel beside the results. Finer grains (--set diameter), projected as D^-4 at the
--            measured 1e7 particle-steps/s a thread: 14 mm about 24 min, 10 mm 1.5 h, 5 mm a day,
--            2 mm 40 days, 1 mm 1.7 years; on 1,000 cores at that rate with perfect scaling, 1 mm in
--            about 15 h (mpirun splits it over ranks: docs/cluster.md). At 14 mm the load servo does
--            not hold its 2000 N (docs/applications.md): the resolution series waits for its retuning.
--     smoke: k = 0.03 (18 mm, 6 mm wide: shrunk so that the layer needs only a few hundred spheres;
--            its 0.3 mm lugs are far below the grain size), 4 mm of snow, 8 mm of travel
--            (seconds; the test suite). It checks that the scene runs, not the physics.
--   slip = 0.2: slip ratio s = 1 - v / (omega R), below 1 (0: pure rolling; < 0: braking)
--   speed = 2: translation speed v, m/s
--   load = 0: vertical load, N (0: the fidelity's, 2000 N x k^2)
--   density = 400: snow density, kg/m3, within 250 - 570
--   depth = 0: snow depth, m (0: the fidelity's)
--   travel = 0: rolled distance, m (0: the fidelity's)
--   ratio = 0.2: bond radius / particle radius (the paper: 0.05 - 0.5)
--   seed = 1: packing seed
--   every = 0: VTK frame interval, s (0: 20 frames over the run)
--   diameter = 0: grain diameter, m (0: the fidelity's: 1 mm, 20 mm at real)
--   rolling = 0.2: the ice's rolling friction (firn.snow.rounded's 0.3 for the bevameter's snow)
--   bekker_n = 2.90, bekker_k = 56600: the snow's pressure-sinkage law p = k z^n (kN/m^2, z in m) for
--     the Bekker reference; the defaults are scenes/bevameter.lua's fit for the sintered 20 mm snow at
--     b = 0.2 m, the tyre's width: k = k_c / b + k_phi = 2125 / 0.2 + 45970 (docs/applications.md)
-- Prints: result mean_traction (N), mean_load (N, next to its target), mean_sinkage (m),
--   bekker_sinkage and bekker_compaction_resistance (Bekker's rigid wheel at the mean load; real only),
--   mean_driving_torque (N m), mean_rolling_resistance (N), traction_coefficient and
--   rolling_resistance_coefficient (over the mean load), omega (rad/s) and the packing's density.
-- Writes: tyre.csv (time_s, stage: 0 sink / 1 roll, distance_m: the axle's x, traction_N, load_N,
--   torque_y_Nm and rolling_resistance_N: means over each row's interval, sinkage_m: at the row,
--   tyre_z_m, bonds), particles.pvd, bonds.pvd, tool_tyre.pvd.
local p = firn.params { fidelity = "smoke", slip = 0.2, speed = 2.0, load = 0.0, density = 400.0, depth = 0.0,
                        travel = 0.0, ratio = 0.2, seed = 1, every = 0.0, diameter = 0.0, rolling = 0.2,
                        bekker_n = 2.90, bekker_k = 56600.0 }

local levels = {
  smoke = { scale = 0.03, depth = 0.004, travel = 0.008, sink = 0.001 },
  fast = { scale = 0.1, depth = 0.006, travel = 0.020, sink = 0.003 },
  paper = { scale = 1.0, depth = 0.15, travel = 1.0, sink = 0.05 },
  -- The full tyre in coarse grains (docs/applications.md): settled snow, 5 grains beside the tyre.
  real = { scale = 1.0, depth = 0.2, travel = 0.6, sink = 0.15, diameter = 0.02, packing = "settling", walls = 2 },
}
local fidelity = require "lib.fidelity"
local terra = require "lib.terramechanics"
local level = fidelity.choose(p, levels, { "depth", "travel", "diameter" })
local grain = level.diameter or 1e-3
if p.density < 250 or p.density > 570 then
  error("density must be within 250 - 570 kg/m3 (sintered snow), got " .. p.density)
end
if not (p.slip < 1) then error("slip must be below 1 (1: the tyre spins without moving), got " .. p.slip) end
fidelity.positive(p, { "speed" }, { speed = "m/s" })
if p.load < 0 then error("load must be >= 0 (0: the fidelity's), got " .. p.load) end
local s = level.scale
local R = 0.3 * s                          -- rolling radius: over the lugs, m
local half_width = 0.1 * s                 -- m
local depth, travel = level.depth, level.travel
local load = p.load > 0 and p.load or 2000 * s ^ 2
local v = p.speed
local omega = v / (R * (1 - p.slip))
local max_speed = 0.5                      -- the servo's top vertical speed, m/s
local gain = 5 * max_speed / load          -- m/(s N): the rolling's servo gain
local filter_time = 2e-4 * s               -- s: the rolling's servo filters the load over this time
local integral_time = 0.02 * s             -- s: and integrates its error with this time

-- The paper's Table 1 (ice) and Table 2 (bonds).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3,
                            restitution = 0.2, rolling_friction = p.rolling }
local sim = firn.simulation { timestep_fraction = 0.5, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd" }, expected_speed = 2 * omega * R }
local margin = math.max(1e-3, 0.3 * half_width, level.diameter and 5 * grain or 0)   -- beside the tyre, m
local x_min, x_max = -0.7 * R - margin, travel + 0.7 * R + margin
local y_half = half_width + margin
local snow = sim:pack { region = firn.box { min = { x_min, -y_half, 0 }, max = { x_max, y_half, depth } },
                        diameter = grain, density = p.density, material = ice, seed = p.seed, method = level.packing }
-- The paper's bonds (Table 1: Eb = 90 GPa, 2 MPa strengths: sim:bond's defaults).
sim:bond { particles = snow, distance = 1.1, ratio = p.ratio }
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice, name = "floor" }
local length, centre = x_max - x_min, (x_min + x_max) / 2
-- The walls stand as high as the layer, so that loose snow spills over them; at real size twice as
-- high: a 20 mm grain sliding along a wall's top edge crosses in and out of the rectangle, and each
-- return reads its approach as an overlap at once (a rectangle's edges are not contact features; the
-- real tyre blew up so at t = 0.37 s).
local wall_half = depth / 2 * (level.walls or 1)
for _, side in ipairs { -1, 1 } do
  sim:plane { name = side < 0 and "end x-" or "end x+", point = { side < 0 and x_min or x_max, 0, wall_half },
              normal = { -side, 0, 0 }, axis_u = { 0, 1, 0 }, half_u = y_half, half_v = wall_half,
              material = ice }
  sim:plane { name = side < 0 and "side y-" or "side y+", point = { centre, side * y_half, wall_half },
              normal = { 0, -side, 0 }, axis_u = { 1, 0, 0 }, half_u = length / 2, half_v = wall_half,
              material = ice }
end

-- The tyre stands with a lug tip 0.2 mm above the snow; the axle is its pivot (the mesh origin).
local z_touch = depth + R                  -- axle height at which the lug tip meets the surface
local tyre
-- The load servo of the rolling, a PI controller on the filtered load (see the header).
local servo = { t = nil, load = 0, integral = 0, step = nil }
local function clamp(x) return math.max(-max_speed, math.min(max_speed, x)) end
local function roll_velocity(t)
  local fz = tyre:force()[3]
  local dt = servo.t and t - servo.t or math.huge
  -- A gap of more than a few steps since the last call is the first call (or one for the time step
  -- estimate): start the filter there. (In time steps, not seconds: 20 mm grains step at 1.35e-6 s.)
  servo.step = servo.step or sim:time_step().chosen
  if dt > 3 * servo.step then
    servo.load, servo.integral = fz, 0
  elseif dt > 0 then
    servo.load = servo.load + (fz - servo.load) * math.min(1, dt / filter_time)
    servo.integral = clamp(servo.integral + gain / integral_time * (load - servo.load) * dt)
  end
  servo.t = t
  return { v, 0, -clamp(gain * (load - servo.load) + servo.integral) }
end
local roll_time = travel / v
tyre = sim:tool { mesh = "../resources/meshes/tyre.obj", scale = 0.001 * s, at = { 0, 0, z_touch + 0.2e-3 },
                  material = ice, name = "tyre",
                  stages = {
                    { name = "sink", duration = level.sink,
                      servo = { axis = { 0, 0, -1 }, force = load, max_speed = max_speed,
                                gain = max_speed / load } },
                    { name = "roll", duration = roll_time, velocity = roll_velocity,
                      angular_velocity = { 0, omega, 0 } },
                  } }

local function distance() return tyre:position()[1] end
local function sinkage() return z_touch - tyre:position()[3] end
local total = level.sink + roll_time
local averaged_from = level.sink + roll_time / 2   -- the second half of the rolling

-- The record's tool columns are interval means. The rolling resistance needs the torque and the
-- force of the same interval, so the first tool column takes both (tool:mean_torque is the mean
-- since the last tool:mean_force call; this record is their only caller) and keeps them for the
-- next columns, and the rows of the second half of the rolling add up to the printed means.
local mean = { fx = 0, fz = 0, ty = 0 }
local sum = { n = 0, fx = 0, fz = 0, ty = 0, sinkage = 0 }
local function sample()
  local t = tyre:mean_torque()
  local f = tyre:mean_force()
  mean.fx, mean.fz, mean.ty = f[1], f[3], t[2]
  if sim:time() > averaged_from + 1e-12 then
    sum.n, sum.fx, sum.fz, sum.ty = sum.n + 1, sum.fx + f[1], sum.fz + f[3], sum.ty + t[2]
    sum.sinkage = sum.sinkage + sinkage()
  end
  return mean.fx
end
sim:output { every = p.every > 0 and p.every or total / 20 }
sim:record { every = total / 300,
             columns = { "time", { "stage", function() return tyre:stage() == "sink" and 0 or 1 end },
                         { "distance", distance, "m" }, { "traction_N", sample },
                         { "load_N", function() return mean.fz end },
                         { "torque_y_Nm", function() return mean.ty end },
                         { "rolling_resistance_N", function() return -mean.ty / R - mean.fx end },
                         { "sinkage", sinkage, "m" }, "tyre.z", "bonds_intact", "bonds_broken" } }

sim:run { time = level.sink }
local sunk = sinkage()
sim:run { time = roll_time }
if sum.n == 0 and sim:step_count() > 0 then error("no record row fell in the second half of the rolling") end
local n = math.max(sum.n, 1)   -- no rows under firn check, which steps nothing
local f = { sum.fx / n, 0, sum.fz / n }
local t = { 0, sum.ty / n, 0 }

local function over(a, b) return b ~= 0 and a / b or 0 end   -- 0 under firn check
local torque = -t[2]
local resistance = torque / R - f[1]
firn.result("mean_traction", f[1], "N",
            "net traction (drawbar pull), > 0 forward; mean over the second half of the rolling")
firn.result("mean_load", f[3], "N", string.format("the servo's target %.4g", load))
firn.result("mean_sinkage", sum.sinkage / n, "m", string.format("%.3g after the sink stage", sunk))
firn.result("mean_driving_torque", torque, "N m", "-Ty, > 0 for a driven tyre")
firn.result("mean_rolling_resistance", resistance, "N", "T / R - Fx")
firn.result("traction_coefficient", over(f[1], f[3]), "-", "Fx / Fz")
firn.result("rolling_resistance_coefficient", over(resistance, f[3]), "-",
            "(T / R - Fx) / Fz; tyres on snow: roughly 0.02 (packed) to 0.3 (deep, soft)")
firn.result("omega", omega, "rad/s", string.format("v / (R (1 - slip)), R = %.4g m", R))
firn.result("density", snow.density, "kg/m3", tostring(p.density))
-- Bekker's rigid wheel (lib/terramechanics.lua) on the bevameter's law of this snow, for the tyre's
-- width and radius over the lugs and the measured load; at real size only (the law was measured
-- with 0.1-0.2 m plates, it does not carry to the scaled-down tyres).
if p.fidelity == "real" and f[3] > 0 then
  local ok, wheel = pcall(terra.rigid_wheel, { load = f[3], radius = R, width = 2 * half_width,
                                                k = p.bekker_k * 1e3, n = p.bekker_n })
  if ok then
    firn.result("bekker_sinkage", wheel.sinkage, "m", ("Bekker's rigid wheel, p = %.4g z^%.3g kN/m^2"):format(
      p.bekker_k, p.bekker_n))
    firn.result("bekker_compaction_resistance", wheel.compaction_resistance, "N",
                "b k z0^(n+1) / (n+1): the motion resistance of compaction alone")
  else
    print("tyre: Bekker's wheel: " .. tostring(wheel))
  end
end
