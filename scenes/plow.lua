-- Snow plow: a curved moldboard blade (resources/meshes/plow_blade.stl, 600 mm wide, R 400 mm,
-- 75 deg arc, 300 mm high) pushed at constant speed along -x through a layer of sintered snow
-- (bonded 1 mm ice spheres) lying on a rigid floor (a road), gravity on. The blade's cutting edge
-- skims the floor (height param `clearance`), its working face faces the direction of travel, and
-- it is turned by a yaw `angle` about the vertical, so snow slides along it to the trailing end.
-- Records the draft force (the snow's resistance along the travel), the vertical force and the side
-- force against the travelled distance, and prints their means over the steady-state part of the
-- push: THE SECOND HALF OF THE TRAVEL (the first half fills the blade's face).
--
-- Geometry (s = the fidelity's blade scale, on top of the mesh's mm -> m factor 0.001):
--   blade: width 0.6 s, height 0.3 s; its cutting edge centre starts at the origin, the edge along
--          y turned by `angle`; it travels `travel` along -x.
--   snow:  a box from the floor to `depth`, as wide as the blade reaches below the snow surface plus
--          a margin on each side (which stays bonded and must be cut), from just ahead of the blade's
--          leading end to beyond the end of the travel.
--   walls: the floor, and three walls only as high as the layer at its far end and its sides. They
--          stand for the snow that goes on beyond the modelled patch: without them the bonded layer
--          slides ahead of the blade as one slab (hardly a bond breaks); loose snow heaped above
--          the layer spills over them.
--
-- Parameters (--set key=value):
--   fidelity = smoke | fast | paper: what changes is only the size (blade scale, depth, travel);
--              the material and the bonds (Eb = 90 GPa) are the paper's at every level; the step is
--              0.5 x the critical one, which the stiff bonds set (7.3e-8 s at ratio 0.2; the paper: 1e-7 s).
--     paper: the full blade (s = 1, 600 mm), 0.1 m of snow, 0.5 m of travel: a realistic
--            engineering size. About 5e7 spheres and 2.5e6 steps at 2 m/s (1.3e14 particle-steps):
--            most of a year at Firn's present 5e6 particle-steps/s on 2 cores (even its packing
--            takes long). It is here as the target.
--     fast:  the blade scaled by s = 0.05 (30 mm wide, 15 mm high), 6 mm of snow, 25 mm of travel
--            (about 8,000 spheres, 180,000 steps of 0.5 x critical: 10-15 minutes on 2 cores).
--     smoke: the blade scaled by s = 0.02 (12 mm wide, 6 mm high: shrunk so that the layer needs
--            only a few hundred spheres), 3 mm of snow, 10 mm of travel (seconds; the test suite).
--            With 3 grains of depth this checks that the scene runs, not the physics.
--   speed = 2: blade speed, m/s
--   angle = 30: yaw of the blade about +z, degrees (0: the blade square to the travel; > 0: its
--               +y end leads, the snow goes to the -y end), within (-60, 60)
--   density = 400: snow density, kg/m3, within 250 - 570
--   depth = 0: snow depth, m (0: the fidelity's)
--   ratio = 0.2: bond radius / particle radius (the paper: 0.05 - 0.5)
--   clearance = 0: height of the cutting edge above the floor, m
--   travel = 0: travelled distance, m (0: the fidelity's)
--   seed = 1: packing seed
--   every = 0: VTK frame interval, s (0: 20 frames over the push)
-- Prints: result mean_draft_force (N, = the mean of plow.fx: > 0 resists the push),
--   mean_vertical_force (N, negative: the snow presses the blade down), mean_side_force (N, along
--   +y), draft_per_area (kPa: the draft over the cut cross-section, (depth - clearance) x the
--   blade's width across the travel, next to two references: the snow's momentum flux rho v^2, what
--   merely setting the cut snow moving at the blade's speed costs, and the model snow's compressive
--   strength), travelled (m) and the packing's density.
-- Writes: plow.csv (time_s, distance_m: travelled along -x, plow_fx_N/fy/fz: the interval mean
--   force of the snow on the blade, plow_x_m, bonds), particles.pvd, bonds.pvd, tool_plow.pvd.
local p = firn.params { fidelity = "smoke", speed = 2.0, angle = 30.0, density = 400.0, depth = 0.0,
                        ratio = 0.2, clearance = 0.0, travel = 0.0, seed = 1, every = 0.0 }

local levels = {
  smoke = { scale = 0.02, depth = 0.003, travel = 0.010, margin = 0.001 },
  fast = { scale = 0.05, depth = 0.006, travel = 0.025, margin = 0.003 },
  paper = { scale = 1.0, depth = 0.10, travel = 0.5, margin = 0.05 },
}
local fidelity = require "lib.fidelity"
local level = fidelity.choose(p, levels, { "depth", "travel" })
if p.density < 250 or p.density > 570 then
  error("density must be within 250 - 570 kg/m3 (sintered snow), got " .. p.density)
end
fidelity.positive(p, { "speed" }, { speed = "m/s" })
if not (math.abs(p.angle) < 60) then error("angle must be within (-60, 60) degrees, got " .. p.angle) end
if p.clearance < 0 then error("clearance must be >= 0, got " .. p.clearance) end
local depth, travel = level.depth, level.travel
local s = level.scale
local width = 0.6 * s                     -- blade width, m
local height = 0.29777 * s                -- blade height (top of the working face), m
if p.clearance >= depth then
  error("clearance " .. p.clearance .. " m is not below the snow depth " .. depth .. " m")
end
if depth > height then
  print(string.format("plow: warning: the snow (%g m) is deeper than the blade is high (%g m)", depth, height))
end

local yaw = math.rad(p.angle)
local half_span = 0.5 * width * math.abs(math.sin(yaw))   -- how far the blade's ends lie ahead of its centre
local swept = width * math.cos(yaw)                         -- the blade's width across the travel
local gap = 0.5e-3                                          -- space between the blade's leading end and the snow
-- How far across the travel the blade reaches below the snow surface: its back skin (radius 0.4 s,
-- tangent to the floor at the cutting edge) runs a = sqrt(R^2 - (R - h)^2) back from the edge up to height h.
local R = 0.4 * s
local h = math.min(depth - p.clearance, R)
local reach = math.sqrt(R ^ 2 - (R - h) ^ 2) * math.abs(math.sin(yaw)) + 0.5 * swept

-- The paper's Table 1 (ice) and Table 2 (bonds).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3,
                            restitution = 0.2, rolling_friction = 0.2 }
local sim = firn.simulation { timestep_fraction = 0.5, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd" }, expected_speed = 2 * p.speed }
local x_front = -half_span - gap                     -- the layer's face toward the blade
local x_back = -(travel + 2 * half_span + level.margin)   -- its far end, beyond the travel's end
local y_half = reach + level.margin
local snow = sim:pack { region = firn.box { min = { x_back, -y_half, 0 }, max = { x_front, y_half, depth } },
                        diameter = 1e-3, density = p.density, material = ice, seed = p.seed }
-- The paper's bonds (Table 1: Eb = 90 GPa, 2 MPa strengths: sim:bond's defaults).
sim:bond { particles = snow, distance = 1.1, ratio = p.ratio }
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice, name = "floor" }
-- Three walls as high as the layer, at its far end and its sides, stand for the snow that goes on
-- beyond the modelled patch: they hold the intact layer (which would otherwise slide ahead of the
-- blade as one bonded slab) and let the loose snow heaped above the layer spill over them.
local length = x_front - x_back
sim:plane { name = "end", point = { x_back, 0, depth / 2 }, normal = { 1, 0, 0 }, axis_u = { 0, 1, 0 },
            half_u = y_half, half_v = depth / 2, material = ice }
for _, side in ipairs { -1, 1 } do
  local name = side < 0 and "side y-" or "side y+"
  sim:plane { name = name, point = { (x_back + x_front) / 2, side * y_half, depth / 2 },
              normal = { 0, -side, 0 }, axis_u = { 1, 0, 0 }, half_u = length / 2, half_v = depth / 2,
              material = ice }
end

local duration = travel / p.speed
local plow = sim:tool { mesh = "../resources/meshes/plow_blade.stl", scale = 0.001 * s,
                        rotate = { 0, 0, yaw }, at = { 0, 0, p.clearance }, material = ice, name = "plow",
                        stages = { { name = "push", duration = duration, velocity = { -p.speed, 0, 0 } } } }

local function distance() return -plow:position()[1] end
sim:output { every = p.every > 0 and p.every or duration / 20 }
sim:record { every = duration / 200,
             columns = { "time", { "distance", distance, "m" }, "plow.fx", "plow.fy", "plow.fz", "plow.x",
                         "bonds_intact", "bonds_broken" } }

-- First half: the blade fills; second half: the steady state, averaged by tool:mean_force.
sim:run { time = duration / 2 }
plow:mean_force()   -- restarts the mean
sim:run { time = duration / 2 }
local f = plow:mean_force()

firn.result("mean_draft_force", f[1], "N", "mean over the second half of the travel; > 0 resists the push")
firn.result("mean_vertical_force", f[3], "N", "< 0: the lifted snow presses the blade down")
firn.result("mean_side_force", f[2], "N", "along +y; the snow slides to the trailing (-y) end for angle > 0")
firn.result("draft_per_area", f[1] / (depth - p.clearance) / swept / 1e3, "kPa",
            string.format("above rho v^2 = %.3g kPa; the model snow's compressive strength: about 1-12 kPa " ..
                          "at ratio 0.2 (docs/validation.md)", p.density * p.speed ^ 2 / 1e3))
firn.result("travelled", distance(), "m", tostring(travel))
firn.result("density", snow.density, "kg/m3", tostring(p.density))
