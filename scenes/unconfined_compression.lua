-- Unconfined compression of sintered snow (Theile et al., "Unconfined compression",
-- Fig. 5 and 7). A cylinder of bonded ice spheres stands on a floor; a rigid plate
-- moves down onto it at constant speed. Records the stress-strain curve and prints
-- the compressive strength: the highest stress in the first 10 % of strain.
--
-- Parameters (--set key=value):
--   fidelity = smoke | fast | paper
--     paper: the paper's sample, 40 mm across and 10 mm high, plate at 10 mm/s, to 30 % strain
--            (about 10,500 spheres, 3 million steps of 1e-7 s: hours on 2 cores)
--     fast:  a 20 mm x 5 mm sample, plate at 0.1 m/s, to 15 % strain (minutes)
--     smoke: an 8 mm x 4 mm sample, plate at 0.5 m/s, to 12 % strain (seconds; the test suite)
--     fast and smoke change only the sample size and the plate speed; the material, the
--     bonds and the 1e-7 s step stay the paper's (Tables 1 and 2).
--   snow = rounded (350 kg/m3) | faceted (400 kg/m3): the paper's Table 3 densities
--   ratio = 0.2: bond diameter / particle diameter (the paper fits 0.1, 0.2, 0.3 to its samples)
--   rolling = 0.3: rolling friction (the paper: 0.3 rounded, 0.2 faceted)
--   seed = 1: packing seed
--   speed = 0: plate speed in m/s (0: the fidelity's; e.g. fast at the paper's 0.01 to see the rate effect)
-- Prints: result compressive_strength (kPa), next to the paper's measured range.
local p = firn.params { fidelity = "smoke", snow = "rounded", ratio = 0.2, rolling = 0.3, seed = 1,
                        every = 0.0, speed = 0.0 }

local levels = {
  smoke = { radius = 0.004, height = 0.004, speed = 0.5, strain = 0.12 },
  fast = { radius = 0.010, height = 0.005, speed = 0.1, strain = 0.15 },
  paper = { radius = 0.020, height = 0.010, speed = 0.01, strain = 0.30 },
}
local level = levels[p.fidelity]
if not level then error("fidelity must be smoke, fast or paper, got '" .. p.fidelity .. "'") end
if p.speed > 0 then level.speed = p.speed end
local densities = { rounded = 350, faceted = 400 }
local density = densities[p.snow]
if not density then error("snow must be rounded or faceted, got '" .. p.snow .. "'") end

-- The paper's Table 1.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3,
                            restitution = 0.2, rolling_friction = p.rolling }
local sim = firn.simulation { timestep = 1e-7, gravity = {0, 0, -9.81}, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd2" }, expected_speed = level.speed }
local snow = sim:pack { region = firn.cylinder { base = {0, 0, 0}, radius = level.radius, height = level.height },
                        diameter = 1e-3, density = density, material = ice, seed = p.seed }
sim:bond { particles = snow, distance = 1.1, ratio = p.ratio, stiffness = 9e10, strength = 2e6,
           shear_strength = 2e6 }
sim:plane { point = {0, 0, 0}, normal = {0, 0, 1}, material = ice, name = "floor" }
local plate = sim:plane { point = {0, 0, level.height}, normal = {0, 0, -1}, material = ice,
                          velocity = {0, 0, -level.speed}, name = "plate" }

local area = math.pi * level.radius ^ 2
local function strain() return level.speed * sim:time() / level.height end
local function stress() return plate:force()[3] / area end

local duration = level.strain * level.height / level.speed
local every = p.every > 0 and p.every or duration / 20
sim:output { every = every }
sim:record { every = duration / 400,
             columns = { "time", {"strain", strain}, {"stress_Pa", stress}, "bonds_intact", "bonds_broken" } }
local strength = 0
sim:every { interval = duration / 2000, call = function()
  if strain() <= 0.10 then strength = math.max(strength, stress()) end
end }
sim:run { time = duration }

firn.result("compressive_strength", strength / 1e3, "kPa",
            "1 kPa (2 min sintering) to 10 kPa (1000 min), rounded snow, Fig. 5; model bond ratios 0.1-0.3")
firn.result("density", snow.density, "kg/m3", tostring(density))
