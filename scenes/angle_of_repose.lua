-- Angle of repose of loose snow (Theile et al., "Angle of repose", Fig. 3): 1 mm ice spheres, no
-- bonds, are sieved onto a cylindrical pedestal (repose_cylinder.stl: 50 mm across at paper fidelity)
-- from a sieve 40 mm above its top face. The heap that forms on the pedestal is left to settle (what
-- falls off stops on a catch floor at the pedestal's foot), and its angle is measured on the flank, all
-- around the heap, as the paper did from six perspectives.
--
-- Sieving: every 10 ms a batch of spheres appears at random, non-overlapping positions (sim:insert,
--   seeded with `seed`; never overlapping a sphere already there) in a horizontal disc of radius
--   sieve_radius x the pedestal radius on the axis, at the sieve height, moving down at 0.1 m/s
--   (in 10 ms a batch falls at least 1.5 mm, more than a diameter). A batch covers `coverage` of the
--   disc's area, until the fidelity's count is reached.
--   Then the heap settles: at least the fall time of the last batch, then until the fastest sphere on
--   the pedestal is below 5 mm/s (spheres rolling away on the floor do not count), or for the
--   fidelity's settle time at most.
-- Measuring: the spheres on the pedestal (axis distance < its radius, centre above its top) are sorted
--   by azimuth into 6 sectors of 60 deg (the paper's six perspectives) and by axis distance into bins
--   a diameter (1 mm) wide. The heap surface in a bin is the top of its highest sphere (z + radius), at
--   that sphere's axis distance (a bin without spheres: the bare pedestal, height 0 at the bin's centre). Per sector a
--   straight line is fitted (least squares) to surface height against axis distance over the bins
--   between fit_from and fit_to x the pedestal radius (default 0.4 - 0.9); angle = atan(-slope).
--   Why this window: the sieve rains onto r < 0.3 R, and there the impacts flatten the top (the paper:
--   "flattened on the top due to the impacting particles"; the profiles show a plateau out to about
--   0.4 R); the outermost millimetre rounds off over the pedestal's rim. In between the flank is built
--   by avalanches and its slope is constant within the bins' scatter: the part the paper measured ("up
--   to the point where the heap has a constant slope"). The scene prints every sector's surface profile
--   and angle, so the window can be checked against the heap.
--
-- Parameters (--set key=value):
--   fidelity = smoke | fast | paper
--     paper: the paper's setup: pedestal 50 mm across (the mesh as it is), sieve 40 mm above it, 10,000
--            spheres, ice with E = 9 GPa, step 1e-7 s; 1.5 s of sieving, settling up to 0.4 s (about the
--            paper's 20 million steps, Table 4: many hours on 2 cores)
--     fast:  pedestal scaled by 0.5 (25 mm across, 10 mm high), sieve 20 mm above it, 2,000 spheres
--            (about 1,600 fill a 34 deg cone on it), E = 9 MPa and a step of 5e-6 s; settling up to
--            0.3 s (2 - 3 minutes on one core)
--     smoke: pedestal scaled by 0.3 (15 mm across, 6 mm high), sieve 12 mm above it, 300 spheres,
--            E = 9 MPa, step 5e-6 s, settling up to 0.3 s (about 10 s; the test suite). A heap of a few
--            layers: the angle is rough (about 20 deg at 0.3 / 0.2).
--     fast and smoke change: the pedestal size, and the sieve height and disc with it (geometrically
--     similar; the impacts are slower, 0.77 and 0.60 m/s instead of 1.09 m/s), the sphere count, and
--     Young's modulus (E / 1000) and so the step (5e-6 s = 0.18 x the softer spheres' critical step;
--     the paper's 1e-7 s is 0.11 x for ice). E / 1000 because the static angle is set by the friction
--     coefficients, not by the contact stiffness: on a 20 mm pedestal with 1,000 spheres (sieve_radius
--     0.5, coverage 0.15), E = 90 MPa (step 2e-6 s) gave 20.4 deg and E = 9 MPa (5e-6 s) 21.4 deg; at
--     friction 0.1 / rolling 0.1 neither E formed a heap at fast fidelity. Overlaps stay below 3 % of
--     the diameter at the fastest impact (0.77 m/s). The spheres stay 1 mm; density, Poisson's ratio, restitution and
--     the friction coefficients stay the paper's.
--   friction = 0.3: ice-ice friction coefficient (sphere-sphere, sphere-pedestal, sphere-floor)
--   rolling = 0.2: rolling friction coefficient (the paper: 0.2 faceted, 0.3 rounded)
--             The paper: 34 deg at friction 0.3 / rolling 0.2, 24 deg at 0.1 / 0.1.
--   pedestal_friction = 0: the sphere-pedestal friction coefficient (0: `friction`; the paper gives none).
--             firn takes the mean of two materials' coefficients, so the pedestal's material gets
--             2 pedestal_friction - friction (needs pedestal_friction >= friction / 2).
--   seed = 1: random seed of the sieve positions
--   count = 0, scale = 0, young = 0, timestep = 0: override the fidelity's sphere count, pedestal scale,
--             Young's modulus (Pa) and time step (s) (0: the fidelity's)
--   fraction = 0: if > 0, the step as this fraction of the critical step instead (firn's, from the
--             first batch: the Rayleigh step here; it follows young and diameter; the fidelities'
--             5e-6 s at 9 MPa is 0.18)
--   diameter = 1e-3: sphere diameter (m); the count (when not given) scales with (1 mm / diameter)^3, so
--             the same volume of snow is sieved; the sieve's batches and the measuring bins follow it
--   law = hertz_mindlin | linear_spring_dashpot: the contact law
--   rolling_model = epsd | epsd2 | cdt: the rolling resistance model (docs/model.md): epsd, the
--             spring of 2.25 kn mu_r^2 R*^2 every Firn scene has used; epsd2, LIGGGHTS's stiffer kt R*^2
--             (docs/validation.md, "Code to code")
--   unsafe = false: allow a step above 0.5 x critical (and above critical: firn.simulation's
--             unsafe_timestep), to measure what such a step does; the watchdog still stops a blow-up
--   sieve_radius = 0.3: radius of the sieve disc, fraction of the pedestal radius
--   coverage = 0.3: fraction of the sieve disc's area one batch covers (sets the sieving rate:
--             about 6,700 spheres/s at paper fidelity, 1,600/s fast, 600/s smoke)
--   fit_from = 0.4, fit_to = 0.9: the fitted part of the flank, fractions of the pedestal radius
--   every = 0: VTK frame interval, s (0: 0.05 s)
--   sort_every = 20: firn.simulation's sort_every (re-sorting spheres along a Morton curve; 0: never)
-- Prints: what the fidelity sets, the time step against the critical one, when the heap stopped, each
--   sector's surface profile and angle; result angle_of_repose (deg, mean of the six sectors),
--   angle_of_repose_spread (deg, standard deviation across the sectors), heap_particles (spheres on the
--   pedestal) and heap_height (m, the top of the highest sphere above the pedestal).
-- Writes: angle_of_repose.csv (time_s, particles, kinetic_energy_J, max_speed_m_per_s every 5 ms), particles.pvd,
--   tool_pedestal.pvd (the pedestal).
--
-- Measured with this scene (one thread of a shared 2-core machine):
--   smoke, 0.3 / 0.2: 19.9, 20.6, 21.8 deg (seeds 1, 2, 3; 6 - 8 s each)
--   fast, 0.3 / 0.2: 25.6 deg, spread 3.7 deg (1,671 spheres on the pedestal, 6.3 mm high; 95 - 150 s);
--     at half the sieving rate (coverage 0.15) 27.1 deg, spread 1.3 deg (176 s)
--   fast, 0.1 / 0.1: no heap (290 spheres left as a patchy single layer; the rest slid off the smooth
--     pedestal: the paper's 24 deg is not reproduced); with pedestal_friction = 0.5 a heap of about 3 layers.
--   paper: not run (hours). Both fast values are below the paper's; the heap's size (25 diameters
--   across), the pedestal's friction and the sieving rate all move the angle.
local p = firn.params { fidelity = "smoke", friction = 0.3, rolling = 0.2, seed = 1, count = 0, scale = 0.0,
                        young = 0.0, timestep = 0.0, fraction = 0.0, diameter = 1e-3,
                        law = "hertz_mindlin", rolling_model = "epsd", sieve_radius = 0.3, coverage = 0.3,
                        fit_from = 0.4, fit_to = 0.9, every = 0.0, sort_every = 20, unsafe = false,
                        pedestal_friction = 0.0 }

local levels = {
  smoke = { scale = 0.3, count = 300, young = 9e6, timestep = 5e-6, settle = 0.3 },
  fast = { scale = 0.5, count = 2000, young = 9e6, timestep = 5e-6, settle = 0.3 },
  paper = { scale = 1.0, count = 10000, young = 9e9, timestep = 1e-7, settle = 0.4 },
}
local fidelity = require "lib.fidelity"
local level = fidelity.choose(p, levels, { "scale", "young", "timestep" })
fidelity.positive(p, { "diameter" }, { diameter = "m" })
-- The same volume of snow as 1 mm spheres of the fidelity's count.
level.count = math.max(1, math.floor(level.count * (1e-3 / p.diameter) ^ 3 + 0.5))
if p.count ~= 0 then level.count = p.count end
if level.count < 1 or level.count ~= math.floor(level.count) then
  error("count must be a whole number >= 1 (0: the fidelity's), got " .. p.count)
end
if not (p.sieve_radius > 0 and p.sieve_radius <= 1) then
  error("sieve_radius must be in (0, 1], got " .. p.sieve_radius)
end
if not (p.coverage > 0 and p.coverage <= 0.45) then error("coverage must be in (0, 0.45], got " .. p.coverage) end
if not (p.fit_from >= 0 and p.fit_from < p.fit_to and p.fit_to <= 1) then
  error("need 0 <= fit_from < fit_to <= 1, got " .. p.fit_from .. " and " .. p.fit_to)
end
if p.friction < 0 or p.rolling < 0 then error("friction and rolling must be >= 0") end
if p.pedestal_friction ~= 0 and p.pedestal_friction < p.friction / 2 then
  error("pedestal_friction must be >= friction / 2 (a contact takes the mean of its two materials' coefficients), got "
        .. p.pedestal_friction)
end

local radius = p.diameter / 2                -- sphere radius (1 mm spheres unless `diameter`)
local pedestal_radius = 0.025 * level.scale  -- repose_cylinder.stl: 50 mm across, 20 mm high, top at z = 0
local pedestal_height = 0.020 * level.scale
local sieve_height = 0.040 * level.scale     -- above the pedestal top (z = 0)
local sieve_disc = p.sieve_radius * pedestal_radius
local count = level.count
local drop_speed = 0.1                       -- m/s, down, as the spheres leave the sieve
local interval = 0.01                        -- s between batches
local g = 9.81
-- A heap needs grains enough across the pedestal to have a flank (docs/speed-accuracy.md, "The grain size").
if 2 * pedestal_radius / p.diameter < 10 then
  error(("the pedestal is %.3g grains across (%g mm of %g mm grains), fewer than 10: too few for a heap with a "
         .. "flank; use smaller grains or a larger fidelity"):format(2 * pedestal_radius / p.diameter,
                                                                    2e3 * pedestal_radius, 1e3 * p.diameter))
end
if sieve_disc < 2 * radius then
  error("the sieve disc (sieve_radius x the pedestal radius) must be at least a sphere diameter across")
end
local batch = math.max(1, math.floor(p.coverage * sieve_disc ^ 2 / radius ^ 2))
-- The fastest impact: from the sieve onto the catch floor at the pedestal's foot.
local impact_speed = math.sqrt(drop_speed ^ 2 + 2 * g * (sieve_height + pedestal_height))
print(string.format("angle_of_repose: fidelity %s: pedestal %g mm across (mesh x %g), sieve %g mm above it, "
                    .. "%d spheres, "
                    .. "E = %g Pa, step %s, settling up to %g s%s", p.fidelity, 2e3 * pedestal_radius, level.scale,
                    1e3 * sieve_height, count, level.young,
                    p.fraction > 0 and p.fraction .. " x critical" or level.timestep .. " s", level.settle,
                    p.fidelity == "paper" and " (the paper's setup)"
                      or " (the paper: 50 mm, 40 mm, 10000, 9e9 Pa, 1e-7 s)"))
print(string.format("angle_of_repose: friction %g, rolling friction %g (%s); batches of %d every %g s in a disc of "
                    .. "radius %g mm; impacts up to %.2f m/s", p.friction, p.rolling, p.rolling_model, batch, interval,
                    1e3 * sieve_disc, impact_speed))

-- The paper's Table 1 (ice at -5 deg C); friction and rolling friction as fitted in the paper.
local ice = firn.material { name = "ice", density = 917, young = level.young, poisson = 0.3, friction = p.friction,
                            restitution = 0.2, rolling_friction = p.rolling }
-- Skin given: the simulation starts with no spheres, and the skin is not re-derived as they are added.
-- The fidelity's step (or --set timestep), or --set fraction of the critical one (lib/timestep.lua).
local timestep = require "lib.timestep"
local step = timestep({ dt = 0, fraction = p.fraction }, { dt = level.timestep })
local sim = firn.simulation { timestep = step.timestep, timestep_fraction = step.timestep_fraction,
                              gravity = {0, 0, -g}, contact = p.law,
                              contact_options = { rolling = p.rolling_model }, expected_speed = 1.2 * impact_speed,
                              skin = 0.3 * radius, sort_every = p.sort_every, unsafe_timestep = p.unsafe }
-- The pedestal's own material: a contact takes the mean of the two materials' friction coefficients,
-- so for a sphere-pedestal coefficient pf the pedestal's is 2 pf - friction.
local pedestal_material = ice
if p.pedestal_friction ~= 0 then
  pedestal_material = firn.material { name = "pedestal", density = 917, young = level.young, poisson = 0.3,
                                      friction = 2 * p.pedestal_friction - p.friction, restitution = 0.2,
                                      rolling_friction = p.rolling }
end
sim:tool { mesh = "../resources/meshes/repose_cylinder.stl", scale = 0.001 * level.scale, material = pedestal_material,
           name = "pedestal" }
sim:plane { point = {0, 0, -pedestal_height}, normal = {0, 0, 1}, material = ice, name = "floor" }

-- The sieve: built-in insertion (sim:insert) places each batch at random in a disc one sphere thick
-- at the sieve height, never overlapping a sphere already there, every `interval` s.
local sieve = sim:insert { name = "sieve", region = firn.cylinder { base = { 0, 0, sieve_height }, radius = sieve_disc,
                                                                    height = 2.02 * radius },
                           rate = batch / interval, every = interval, count = count, diameter = 2 * radius,
                           material = ice, velocity = { 0, 0, -drop_speed }, seed = p.seed }

local ts = sim:time_step()
print(string.format("angle_of_repose: time step %g s = %.3f x critical %g s (limited by %s)", ts.chosen, ts.fraction,
                    ts.critical, ts.limited_by))
if ts.fraction > 0.5 and not p.unsafe then
  error(string.format("time step %g s is %.2f x the critical one: keep it below 0.5 (or --set unsafe=true)", ts.chosen, ts.fraction))
end

sim:output { every = p.every > 0 and p.every or 0.05 }
sim:record { every = 0.005, columns = { "time", "particles", "kinetic_energy", "max_speed" } }

-- Sieve, then settle: at least the fall time of the last batch, then until everything is nearly still.
-- The loops count simulated time themselves (`clock`): in `firn check` nothing is stepped and
-- sim:time() stays 0, so a loop on sim:time() would never end there.
local clock = 0
local function advance(t) sim:run { time = t }; clock = clock + t end
local batches = math.ceil(count / batch)
local fall_time = math.sqrt(2 * (sieve_height + pedestal_height) / g)
advance(batches * interval)
local stepped = sim:time() > 0  -- false in firn check, which steps nothing (nor prints profiles then)
local extra = 0  -- batches the rejection sampling could not fill completely (rare) are made up
while stepped and sieve:inserted() < count and extra < batches do advance(interval); extra = extra + 1 end
advance(fall_time)
local stop = clock + level.settle
-- Settled: the fastest sphere on or above the pedestal (axis distance < its radius + 1 mm, above the
-- floor) is below 5 mm/s. Those that fell off may still roll on the floor; they do not count.
local settle_speed = 0.005
local near_pedestal = firn.cylinder { base = { 0, 0, -pedestal_height }, radius = pedestal_radius + 3 * radius, height = 1e3 }
local function heap_speed()
  local v2 = 0
  local q = sim:particles_in { region = near_pedestal }  -- one bulk query, then the exact test
  for n = 1, q.count do
    if q.x[n] ^ 2 + q.y[n] ^ 2 < (pedestal_radius + 2 * radius) ^ 2 and q.z[n] > -pedestal_height + 2 * radius then
      v2 = math.max(v2, q.vx[n] ^ 2 + q.vy[n] ^ 2 + q.vz[n] ^ 2)
    end
  end
  return math.sqrt(v2)
end
while clock < stop and heap_speed() > settle_speed do advance(0.02) end
local speed = heap_speed()
if stepped then print(string.format("angle_of_repose: %d spheres sieved; stopped at t = %.3f s with the fastest on the "
                                    .. "pedestal at %.4f m/s (%s; fastest of all %.4f m/s)", sieve:inserted(), sim:time(), speed,
                                    speed <= settle_speed and "settled" or "the time limit", sim:max_speed())) end

-- Measure (scenes/lib/heap.lua; heap_measure.lua measures another code's heap with the same code).
local heap = require "lib.heap"
local m = heap.measure(sim, { pedestal_radius = pedestal_radius, pedestal_height = pedestal_height, radius = radius,
                              fit_from = p.fit_from, fit_to = p.fit_to, verbose = stepped })
local mean, spread, on_pedestal, height = m.mean, m.spread, m.on_pedestal, m.height
firn.result("angle_of_repose", mean, "deg",
            "34 deg at friction 0.3 / rolling 0.2; 24 deg at 0.1 / 0.1; measured 36 (rounded), 33.4 (faceted)")
firn.result("angle_of_repose_spread", spread, "deg",
            "standard deviation across the 6 sectors; the measured angles: about 1 deg over 8 repeats")
firn.result("heap_particles", on_pedestal, "-", "")
firn.result("heap_height", height, "m", "")
