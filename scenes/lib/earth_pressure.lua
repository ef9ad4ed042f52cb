-- The classical references for a wide blade pushing soil (or snow), per metre of blade width:
--
--   local earth = require "lib.earth_pressure"
--   local f = earth.wedge { rake = math.rad(60), depth = 0.2, unit_weight = 3924, cohesion = 500,
--                           friction_angle = math.rad(30), wall_friction_angle = math.rad(17) }
--   f.draft, f.lift (N/m), f.beta (rad), f.force
--   earth.rankine { depth = 0.2, unit_weight = 3924, cohesion = 500, friction_angle = math.rad(30) }
--
-- wedge: the Reece (1964) / McKyes (1985, "Soil Cutting and Tillage", ch. 4) wide-blade
-- equation. A flat blade of rake angle alpha (from the horizontal, on the soil's side; 90 deg:
-- vertical) works to a depth d; the soil fails along a plane from the blade's tip rising ahead
-- at beta to the surface. The wedge between blade and plane is in limit equilibrium under
--   its weight W = gamma d^2 (cot alpha + cot beta) / 2 and the surcharge q d (cot alpha + cot beta),
--   the cohesion C = c d / sin beta along the plane and the adhesion Ca = ca d / sin alpha along
--   the blade (both against the wedge's sliding up them),
--   the plane's reaction R at phi to its normal and the blade's force P at delta to its normal,
--   and the momentum the wedge gives the soil it takes in, F = rho v^2 d sin alpha / sin(alpha + beta)
--   along the plane (the soil enters at rest and leaves with the wedge's velocity).
-- Resolving along the normal to R eliminates it:
--   P = [(W + Q) sin(beta + phi) + (C + F) cos phi - Ca cos(alpha + beta + phi)] / sin(alpha + delta + beta + phi)
-- which is McKyes's P = gamma d^2 N_gamma + c d N_c + q d N_q + ca d N_ca + (gamma v^2 / g) d N_a
-- written out; beta is the one that makes P least (the soil fails where it is weakest). The blade
-- feels -P: its draft (against the travel) P sin(alpha + delta), and P cos(alpha + delta) pressing
-- it down. For a smooth vertical wall (alpha = 90 deg, delta = 0, no inertia) the least P is
-- Rankine's passive force, at beta = 45 deg - phi / 2.
--
-- rankine: the passive force on a smooth vertical wall, gamma d^2 Kp / 2 + 2 c d sqrt(Kp) + q d Kp,
-- Kp = tan^2(45 deg + phi / 2).
local M = {}

local function number(options, key, default, low)
  local value = options[key]
  if value == nil then value = default end
  if type(value) ~= "number" or value ~= value then
    error(("earth_pressure: key '%s' must be a number, got %s"):format(key, tostring(value)), 3)
  end
  if low and value < low then
    error(("earth_pressure: key '%s' must be >= %g, got %g"):format(key, low, value), 3)
  end
  return value
end

local function read(options)
  local o = {
    rake = number(options, "rake", math.pi / 2),
    depth = number(options, "depth", nil, 0),
    unit_weight = number(options, "unit_weight", nil, 0),
    cohesion = number(options, "cohesion", 0, 0),
    adhesion = number(options, "adhesion", 0, 0),
    surcharge = number(options, "surcharge", 0, 0),
    friction_angle = number(options, "friction_angle", nil, 0),
    wall_friction_angle = number(options, "wall_friction_angle", 0, 0),
    density = number(options, "density", 0, 0),
    speed = number(options, "speed", 0, 0),
  }
  if not (o.rake > 0 and o.rake < math.pi) then
    error(("earth_pressure: rake must be within (0, 180) degrees, got %g deg"):format(math.deg(o.rake)), 3)
  end
  if o.friction_angle >= math.pi / 2 then
    error(("earth_pressure: friction_angle must be below 90 degrees, got %g deg"):format(math.deg(o.friction_angle)), 3)
  end
  return o
end

--- P(beta) per metre of width, and its parts.
local function blade_force(o, beta)
  local a, d, phi, delta = o.rake, o.depth, o.friction_angle, o.wall_friction_angle
  local span = 1 / math.tan(a) + 1 / math.tan(beta)          -- the wedge's top, over d
  local weight = 0.5 * o.unit_weight * d * d * span + o.surcharge * d * span
  local cohesion = o.cohesion * d / math.sin(beta)
  local adhesion = o.adhesion * d / math.sin(a)
  local inertia = o.density * o.speed ^ 2 * d * math.sin(a) / math.sin(a + beta)
  local denominator = math.sin(a + delta + beta + phi)
  if denominator <= 0 then return math.huge end           -- no equilibrium: not a failure mechanism
  return (weight * math.sin(beta + phi) + (cohesion + inertia) * math.cos(phi)
          - adhesion * math.cos(a + beta + phi)) / denominator
end

function M.wedge(options)
  local o = read(options)
  -- The least P over beta: a scan (P may have a kink where the denominator's sign turns), then
  -- a golden-section search in the best cell.
  local n, low, high = 720, 1e-4, math.pi / 2 - 1e-4
  local best, best_beta = math.huge, nil
  for i = 0, n do
    local beta = low + (high - low) * i / n
    local force = blade_force(o, beta)
    if force < best then best, best_beta = force, beta end
  end
  if not best_beta or best == math.huge then
    error("earth_pressure: no failure plane gives equilibrium (rake + wall friction too large)", 2)
  end
  local cell = (high - low) / n
  local a, b = math.max(low, best_beta - cell), math.min(high, best_beta + cell)
  local golden = (math.sqrt(5) - 1) / 2
  for _ = 1, 80 do
    local c, d = b - golden * (b - a), a + golden * (b - a)
    if blade_force(o, c) < blade_force(o, d) then b = d else a = c end
  end
  local beta = 0.5 * (a + b)
  local force = blade_force(o, beta)
  local angle = o.rake + o.wall_friction_angle
  return { force = force, beta = beta, draft = force * math.sin(angle), lift = -force * math.cos(angle) }
end

function M.rankine(options)
  local o = read(options)
  local kp = math.tan(math.pi / 4 + o.friction_angle / 2) ^ 2
  local d = o.depth
  return 0.5 * o.unit_weight * d * d * kp + 2 * o.cohesion * d * math.sqrt(kp) + o.surcharge * d * kp
end

--- Mohr-Coulomb cohesion from an unconfined compressive strength and a friction angle:
--- q_u = 2 c cos(phi) / (1 - sin(phi)).
function M.cohesion_from_unconfined(strength, friction_angle)
  return strength * (1 - math.sin(friction_angle)) / (2 * math.cos(friction_angle))
end

return M
