-- lib.earth_pressure against closed forms it must reproduce: Rankine's passive force (smooth vertical
-- wall, with cohesion and surcharge), Coulomb's passive coefficient for a rough vertical wall, and
-- McKyes's N factors in the book's own form for a raked rough blade. Any mismatch is an error (exit 1);
-- each check prints one `check` line.
local earth = require "lib.earth_pressure"
local rad = math.rad

local check = require "lib.check"

local gamma, d = 3924.0, 0.2
for _, phi_deg in ipairs { 20, 30, 40 } do
  local phi = rad(phi_deg)
  local kp = math.tan(rad(45) + phi / 2) ^ 2
  -- Smooth vertical wall, no cohesion: 0.5 gamma d^2 Kp at beta = 45 - phi/2.
  local f = earth.wedge { rake = rad(90), depth = d, unit_weight = gamma, friction_angle = phi }
  check("rankine_phi" .. phi_deg, f.draft, 0.5 * gamma * d * d * kp, 1e-9)
  check("rankine_beta_phi" .. phi_deg, f.beta, rad(45) - phi / 2, 1e-6)
  check("rankine_lift_phi" .. phi_deg, math.abs(f.lift) + 1, 1, 1e-12)
  -- With cohesion and surcharge the least wedge is still Rankine's (same beta for all three terms).
  local c, q = 800.0, 300.0
  local g = earth.wedge { rake = rad(90), depth = d, unit_weight = gamma, friction_angle = phi, cohesion = c,
                          surcharge = q }
  local want = 0.5 * gamma * d * d * kp + 2 * c * d * math.sqrt(kp) + q * d * kp
  check("rankine_cohesive_phi" .. phi_deg, g.draft, want, 1e-9)
  check("rankine_function_phi" .. phi_deg,
        earth.rankine { depth = d, unit_weight = gamma, friction_angle = phi, cohesion = c, surcharge = q }, want, 1e-12)
  -- Rough vertical wall: Coulomb's passive coefficient (plane failure, level backfill, wall friction delta),
  -- the force at delta to the wall's normal.
  local delta = rad(phi_deg / 2)
  local coulomb = math.cos(phi) ^ 2 /
                  (math.cos(delta) * (1 - math.sqrt(math.sin(phi + delta) * math.sin(phi) / math.cos(delta))) ^ 2)
  local h = earth.wedge { rake = rad(90), depth = d, unit_weight = gamma, friction_angle = phi,
                          wall_friction_angle = delta }
  check("coulomb_phi" .. phi_deg, h.force, 0.5 * gamma * d * d * coulomb, 1e-9)
end

-- A raked rough blade with every term: the least over beta of McKyes's factors written as in the book,
-- found by brute force here.
local alpha, delta, phi = rad(60), rad(16.7), rad(28)
local c, ca, q, rho, v = 600.0, 100.0, 200.0, 400.0, 2.0
local function mckyes(beta)
  local denominator = math.cos(alpha + delta) + math.sin(alpha + delta) / math.tan(beta + phi)
  if denominator <= 0 then return math.huge end   -- alpha + delta + beta + phi past 180 deg: no wedge
  local cot_a, cot_b, cot_bp = 1 / math.tan(alpha), 1 / math.tan(beta), 1 / math.tan(beta + phi)
  local n_gamma = (cot_a + cot_b) / (2 * denominator)
  local n_c = (1 + cot_b * cot_bp) / denominator
  local n_q = (cot_a + cot_b) / denominator
  local n_ca = (1 - cot_a * cot_bp) / denominator
  local n_a = (math.tan(beta) + cot_bp) / (denominator * (1 + math.tan(beta) * cot_a))
  return gamma * d * d * n_gamma + c * d * n_c + q * d * n_q + ca * d * n_ca + rho * v * v * d * n_a
end
local least, least_beta = math.huge, 0
for i = 1, 200000 do
  local beta = rad(90) * i / 200001
  local p = mckyes(beta)
  if p < least then least, least_beta = p, beta end
end
local f = earth.wedge { rake = alpha, depth = d, unit_weight = gamma, friction_angle = phi, wall_friction_angle = delta,
                        cohesion = c, adhesion = ca, surcharge = q, density = rho, speed = v }
check("mckyes_force", f.force, least, 1e-7)
check("mckyes_beta", f.beta, least_beta, 1e-3)
check("mckyes_draft", f.draft, least * math.sin(alpha + delta), 1e-7)
check("mckyes_lift", f.lift, -least * math.cos(alpha + delta), 1e-7)

-- Unconfined strength and cohesion: q_u = 2 c cos(phi) / (1 - sin(phi)).
local cu = earth.cohesion_from_unconfined(1000, rad(30))
check("cohesion_from_unconfined", 2 * cu * math.cos(rad(30)) / (1 - math.sin(rad(30))), 1000, 1e-12)

-- Bad input names the key.
local ok, message = pcall(earth.wedge, { rake = rad(60), depth = d, friction_angle = phi })
if ok or not tostring(message):find("unit_weight", 1, true) then
  error("a missing unit_weight was not refused by name: " .. tostring(message))
end
firn.result("checks_passed", 1, "-")
