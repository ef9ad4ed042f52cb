-- A flat blade at real size pushing a layer of snow on a road (a bulldozer or plow blade): a periodic
-- strip across the blade's width, in coarse-grained snow (docs/model.md, "Coarse-grained snow"), so
-- that the blade stands for a wide one without end effects. The blade (resources/meshes/flat_blade.stl,
-- a face 0.4 m long, raked back at `rake` from the road) moves along +x at constant speed with its
-- cutting edge on the road; the snow ahead of it fails, rises along its face and heaps up in front.
-- Records the draft (the force against the travel) and the lift (the vertical force) per metre of
-- blade width against the travelled distance, and the height of the snow heaped against the face.
-- Prints their means over THE SECOND HALF OF THE TRAVEL next to the classical references for a wide
-- blade (lib/earth_pressure.lua): the Reece/McKyes wedge for the intact layer (its depth, the snow's
-- cohesion and friction angle, the blade's friction, the snow's inertia) and for the heap (its measured
-- height, no cohesion: the heaped snow is broken), and Rankine's passive force.
--
-- Geometry (the strip is periodic along y; x along the travel, z up, the road at z = 0):
--   snow:  a box from the road to `depth`, `width` across (the period), from the blade's face to
--          travel + 4 x depth ahead of it; at its far end a wall as high as the layer stands for the snow
--          that goes on (without it a bonded layer slides ahead as one slab); heaped snow spills over it.
--   blade: its face starts `gap` behind the snow; it travels `travel` along +x.
--
-- Parameters (--set key=value):
--   fidelity = smoke | fast | coarse | fine: the grain size; the snow, the blade, the speed and the
--     geometry (0.2 m of snow, 0.6 m of travel, a 0.12 m strip) are the same at the last three
--     (docs/applications.md, "Resolution": the draft over the second half of the travel, sintered snow)
--     coarse: 20 mm grains, 3,500 spheres, 222,000 steps: 1.5 min on 2 threads; 1032 +- 28 N/m (3 seeds),
--             10 % below the series' extrapolation to fine grains (1146 N/m)
--     fast:   14 mm grains (the default: the coarsest within 10 % of the extrapolation, 6 % below),
--             10,200 spheres, 318,000 steps: 6 min on 1 thread; 1073 N/m
--     fine:   10 mm grains, 28,000 spheres, 445,000 steps: 19 min on 2 threads; 1087 N/m (5 % below)
--     finer, projected (particle-steps grow as D^-4; 1.1e7 per second on 2 threads here): 5 mm about
--             5 h, 2 mm about 8 days, 1 mm (the paper's grains) about 4 months on this machine; on a
--             cluster at this rate per core and perfect scaling, 1 mm on 1,000 cores about 6 h
--             (mpirun splits it over ranks: docs/cluster.md, whose model gives about 0.85 of
--             perfect at 1e5 spheres a rank on InfiniBand; not measured on a cluster)
--     smoke:  20 mm grains, 0.1 m of snow, 0.1 m of travel, a strip 4 grains wide (seconds; the
--             test suite: it checks that the scene runs, not the physics)
--   snow = sintered | loose: bonded rounded snow (firn.snow.rounded, `hours` of sintering) or the same
--          grains unbonded
--   hours = 1: sintering time (h; bond ratio 0.3 (t / 16.7 h)^0.15: 0.197 at 1 h)
--   density = 0: snow density, kg/m3 (0: 400 sintered, 540 loose: as settled, nearly uncompacted)
--   diameter = 0: grain diameter, m (0: the fidelity's; up to 0.02, docs/speed-accuracy.md)
--   depth = 0, travel = 0, width = 0: snow depth, travelled distance, strip width (m; 0: the fidelity's)
--   rake = 60: the blade's angle to the road, degrees, within [30, 90] (90: vertical)
--   speed = 2: blade speed, m/s
--   friction = 0.3: friction coefficient of the ice spheres and of the blade (Table 1's ice)
--   phi = 0, cohesion = -1: the snow's friction angle (deg) and cohesion (Pa) for the references
--        (0 and -1: Firn's own, measured by direct shear of this snow at this grain size, docs/applications.md)
--   seed = 1: packing seed
--   every = 0: VTK frame interval, s (0: 20 frames over the push)
-- Prints: results draft_per_width and lift_per_width (N/m, means over the second half of the travel;
--   lift < 0 presses the blade down), heap_height (m, the same mean), the references mckyes_layer,
--   mckyes_heap and rankine_layer (N/m, draft), the packing's density and the bonds broken.
--   strip_width (m: divide blade_fx_N by it for the force per metre).
-- Writes: blade.csv (time_s, travel_m, heap_height_m, mckyes_heap_N_per_m: McKyes's draft per metre for
--   that heap, blade_fx_N and blade_fz_N: the snow's force on the blade's strip, means over the row's
--   interval, so -blade_fx_N / strip_width is the draft per metre; bonds), particles.pvd, bonds.pvd
--   (sintered), tool_blade.pvd.
local p = firn.params { fidelity = "fast", snow = "sintered", hours = 1.0, density = 0.0, diameter = 0.0, depth = 0.0,
                        travel = 0.0, width = 0.0, rake = 60.0, speed = 2.0, friction = 0.3, phi = 0.0,
                        cohesion = -1.0, seed = 1, every = 0.0 }
local fidelity = require "lib.fidelity"
local earth = require "lib.earth_pressure"
local packing = require "lib.packing"

local levels = {
  smoke = { diameter = 0.02, depth = 0.1, travel = 0.1, width = 0.08 },
  coarse = { diameter = 0.02, depth = 0.2, travel = 0.6, width = 0.12,
             resolution = "20 mm: 10 % below the resolution series' extrapolation (docs/applications.md)" },
  fast = { diameter = 0.014, depth = 0.2, travel = 0.6, width = 0.12,
           resolution = "14 mm, the default: the coarsest grain within 10 % of the resolution series' "
                        .. "extrapolation (6 % below; 20 mm: 10 %, 10 mm: 5 %; docs/applications.md)" },
  fine = { diameter = 0.01, depth = 0.2, travel = 0.6, width = 0.12,
           resolution = "10 mm: 5 % below the resolution series' extrapolation (docs/applications.md)" },
}
local level = fidelity.choose(p, levels, { "diameter", "depth", "travel", "width" })
fidelity.positive(p, { "speed", "hours", "friction" }, { speed = "m/s", hours = "h" })
if p.snow ~= "sintered" and p.snow ~= "loose" then error("snow must be sintered or loose, got '" .. p.snow .. "'") end
if not (p.rake >= 30 and p.rake <= 90) then error("rake must be within [30, 90] degrees, got " .. p.rake) end
local D, depth, travel, width = level.diameter, level.depth, level.travel, level.width
-- Grains across: the strip must hold a few grains side by side (and the periodic grid 3 cells), the
-- layer enough grains deep to fail as a bulk rather than as a few bonds (docs/speed-accuracy.md).
if width < 4 * D then
  error(("the strip is %.3g m wide, %.1f grains of %.3g m: it must be 4 grains wide or more"):format(width, width / D, D))
end
if depth < 5 * D then
  error(("the snow is %.3g m deep, %.1f grains of %.3g m: it must be 5 grains deep or more"):format(depth, depth / D, D))
elseif depth < 10 * D then
  print(("blade: warning: the snow is %.1f grains deep: below 10 grains its strength is that of a few bonds, "
         .. "not of the bulk (docs/speed-accuracy.md, \"The grain size\")"):format(depth / D))
end
local blade_length = 0.4                 -- the face's length in the mesh, m
local alpha = math.rad(p.rake)
if depth > 0.9 * blade_length * math.sin(alpha) then
  error(("the snow (%.3g m) is as deep as the blade is high (%.3g m at %g deg)"):format(depth,
        blade_length * math.sin(alpha), p.rake))
end

local snow = firn.snow.rounded { sintering_hours = p.hours, grain_diameter = D }
local sintered = p.snow == "sintered"
local density = p.density > 0 and p.density or (sintered and 400 or 540)
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = p.friction,
                            restitution = 0.2, rolling_friction = snow.rolling_friction }

local gap = 0.25 * D                      -- between the blade's face and the snow at the start
local length = travel + 4 * depth         -- the layer ahead of the blade: its failure reaches about 2-3 depths
local x_end = length
local sim = firn.simulation {
  timestep_fraction = 0.5, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
  contact_options = { rolling = "epsd" }, expected_speed = 2 * p.speed,
  domain = { min = { -1, -width / 2, -1 }, max = { x_end + 2, width / 2, 3 }, y = "periodic" } }
-- The default density may be out of the strip's reach: then its densest (a density asked for stands).
local layer = packing.pack_or_densest(sim, {
  region = firn.box { min = { 0, -width / 2, 0 }, max = { x_end, width / 2, depth } }, diameter = D,
  density = density, material = ice, seed = p.seed, method = "settling" }, p.density == 0 and "in this strip" or nil)
if layer.target_density ~= density then density = layer.target_density end   -- packed at its densest
if sintered then
  -- The paper's bonds (Table 1: Eb = 90 GPa, 2 MPa strengths: sim:bond's defaults).
  sim:bond { particles = layer, distance = 1.1, ratio = snow.bond_ratio }
end
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice, name = "road" }
sim:plane { name = "end", point = { x_end, 0, depth / 2 }, normal = { -1, 0, 0 }, axis_u = { 0, 1, 0 },
            half_u = width, half_v = depth / 2, material = ice }

local duration = travel / p.speed
-- The mesh's face is the plane x = 0 facing +x; turned about y so that it leans back to `rake`.
local blade = sim:tool { mesh = "../resources/meshes/flat_blade.stl", scale = 0.001, rotate = { 0, alpha - math.pi / 2, 0 },
                         at = { -gap, 0, 0 }, material = ice, name = "blade",
                         stages = { { name = "push", duration = duration, velocity = { p.speed, 0, 0 } } } }
local x_start = blade:position()[1]
local function travelled() return blade:position()[1] - x_start end

-- The references take Firn's own strength of this snow at 20 mm (docs/applications.md, "The snow's
-- strength"): the friction angle from the periodic shear cell (scenes/shear_cell.lua: the peak line of
-- the sintered snow, 30.2 +- 1.2 deg; the residual one of the loose snow, 27.9 +- 2.1 deg), the sintered
-- snow's cohesion from its unconfined strength (the mean stress over 2-10 % strain, 1.96 kPa, as
-- Mohr-Coulomb's c = q_u (1 - sin phi) / (2 cos phi) = 0.57 kPa; the shear cell's own intercept is
-- -0.2 +- 0.2 kPa, so the cohesion is the least certain input). The scaling law keeps them at other
-- grain sizes (docs/model.md; at 14 and 10 mm the shear cell gives 31.4 and 31.7 deg, the same within
-- 1.5 deg); --set phi and cohesion replace them.
local measured = { sintered = { phi = 30, cohesion = earth.cohesion_from_unconfined(1960, math.rad(30)) },
                   loose = { phi = 28, cohesion = 0 } }
local phi = math.rad(p.phi > 0 and p.phi or measured[p.snow].phi)
local cohesion = p.cohesion >= 0 and p.cohesion or measured[p.snow].cohesion
local gamma = density * 9.81
local delta = math.atan(p.friction)
local function wedge(h, c)
  return earth.wedge { rake = alpha, depth = h, unit_weight = gamma, cohesion = c, friction_angle = phi,
                       wall_friction_angle = delta, density = density, speed = p.speed }
end
local layer_reference = wedge(depth, cohesion)

-- The snow heaped against the face: the highest grain top within two grains in front of it.
local normal = { math.sin(alpha), math.cos(alpha) }        -- the face's normal in the x-z plane
local top = blade_length * math.sin(alpha)
-- One query for the grains in a box about that band (over MPI ranks one exchange, not one per grain).
local function heap_height()
  local edge = blade:position()[1]
  local s = math.sin(alpha)  -- >= 0.5: the rake is 30 to 90 deg
  local near = sim:particles_in { region = firn.box { min = { edge - (top + D) / s - D, -width, -D },
                                                      max = { edge + 3 * D / s + D, width, top + D } } }
  local highest = 0
  for k = 1, near.count do
    local x, z, r = near.x[k], near.z[k], near.radius[k]
    local ahead = (x - edge) * normal[1] + z * normal[2]
    if ahead > -r and ahead < 2 * D + r and z < top and z + r > highest then
      highest = z + r
    end
  end
  return highest
end

if level.resolution and p.diameter == 0 then print("blade: resolution: " .. level.resolution) end
print(("blade: %s snow, %.0f kg/m3, grains %.3g m, layer %.3g m deep, strip %.3g m wide (%.1f grains), "
       .. "rake %g deg, %g m/s, %.3g m of travel"):format(p.snow, layer.density, D, depth, width, width / D, p.rake,
       p.speed, travel))
sim:output { every = p.every > 0 and p.every or duration / 20 }
-- The heap's height is measured once a row (a pass over every sphere) and its wedge taken from it.
local row_heap = 0
local function record_heap() row_heap = heap_height(); return row_heap end
sim:record { every = duration / 200,
             columns = { "time", { "travel", travelled, "m" }, { "heap_height", record_heap, "m" },
                         { "mckyes_heap", function() return wedge(math.max(row_heap, 1e-6), 0).draft end, "N/m" },
                         "blade.fx", "blade.fz", "bonds_intact", "bonds_broken" } }

-- First half: the heap builds; second half: averaged (and the heap's height sampled).
sim:run { time = duration / 2 }
blade:mean_force()
local heights, steps = 0, 0
sim:every { interval = duration / 100, call = function() heights, steps = heights + heap_height(), steps + 1 end }
sim:run { time = duration / 2 }
local f = blade:mean_force()
local heap = heights / math.max(steps, 1)
local heap_reference = wedge(heap, 0)
local unit = "N/m"
firn.result("draft_per_width", -f[1] / width, unit, ("McKyes for the layer %.0f, for the heap %.0f N/m"):format(
  layer_reference.draft, heap_reference.draft))
firn.result("lift_per_width", f[3] / width, unit, ("McKyes for the layer %.0f, for the heap %.0f N/m (< 0: down)"):format(
  layer_reference.lift, heap_reference.lift))
firn.result("heap_height", heap, "m", ("the layer: %.3g m"):format(depth))
firn.result("mckyes_layer", layer_reference.draft, unit, ("phi %.1f deg, c %.0f Pa, delta %.1f deg, failure plane at %.1f deg")
  :format(math.deg(phi), cohesion, math.deg(delta), math.deg(layer_reference.beta)))
firn.result("mckyes_heap", heap_reference.draft, unit, "the heap's mean height, no cohesion")
firn.result("rankine_layer", earth.rankine { depth = depth, unit_weight = gamma, cohesion = cohesion, friction_angle = phi },
            unit, "smooth vertical wall, no inertia")
firn.result("strip_width", width, "m", ("%.1f grains"):format(width / D))
firn.result("travelled", travelled(), "m", tostring(travel))
firn.result("density", layer.density, "kg/m3", tostring(density))
