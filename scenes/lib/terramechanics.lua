-- Bekker's rigid wheel on a terrain of pressure-sinkage law p = K z^n (Bekker 1969; Wong, "Theory of
-- Ground Vehicles", ch. 5), the reference of scenes/tyre.lua at real size:
--
--   local terra = require "lib.terramechanics"
--   local w = terra.rigid_wheel { load = 2000, radius = 0.3, width = 0.2, k = 5.66e7, n = 2.9 }
--   w.sinkage (m), w.compaction_resistance (N), w.contact_angle (rad)
--
-- k in Pa / m^n (K = k_c / b + k_phi of a bevameter, converted from kN/m^(n+2): x 1000), n > 0.
-- The wheel's front half meets the terrain from the contact angle theta0 down to its lowest point; at
-- angle theta the terrain is pressed in by z = R (cos theta - cos theta0), and with Bekker the pressure
-- acts vertically, so the load is W = b int_0^x0 p dx with x = R sin theta:
--   W(z0) = b k int_0^theta0 (R (cos t - cos theta0))^n R cos t dt,   cos theta0 = 1 - z0 / R,
-- solved here for z0 by bisection, with the integral by Simpson's rule (no small-sinkage expansion,
-- so any n > 0 works; Bekker's closed form z0 = (3 W / ((3 - n) b k sqrt(2R)))^(2 / (2n + 1)) needs
-- n < 3 and z0 << R). The compaction resistance is the work of pressing a rut per length:
--   R_c = b int_0^z0 p dz = b k z0^(n + 1) / (n + 1).
local M = {}

local function need(options, key)
  local value = options[key]
  if type(value) ~= "number" or not (value > 0) then
    error(("terramechanics: key '%s' must be a number > 0, got %s"):format(key, tostring(value)), 3)
  end
  return value
end

--- The load a wheel of radius r and width b carries at sinkage z0 on p = k z^n.
function M.load_at(z0, r, b, k, n)
  if z0 <= 0 then return 0 end
  local cos0 = math.max(-1, 1 - z0 / r)
  local theta0 = math.acos(cos0)
  local intervals = 400
  local h = theta0 / intervals
  local sum = 0
  for i = 0, intervals do
    local t = i * h
    local z = r * (math.cos(t) - cos0)
    local f = (z > 0 and z ^ n or 0) * r * math.cos(t)
    sum = sum + f * ((i == 0 or i == intervals) and 1 or (i % 2 == 1 and 4 or 2))
  end
  return b * k * sum * h / 3
end

function M.rigid_wheel(options)
  local load, r, b = need(options, "load"), need(options, "radius"), need(options, "width")
  local k, n = need(options, "k"), need(options, "n")
  local low, high = 0, r
  if M.load_at(high, r, b, k, n) < load then
    error(("terramechanics: the wheel sinks to its axle (%.3g m) before the terrain carries %.4g N"):format(r, load), 2)
  end
  for _ = 1, 100 do
    local mid = 0.5 * (low + high)
    if M.load_at(mid, r, b, k, n) < load then low = mid else high = mid end
  end
  local z0 = 0.5 * (low + high)
  return { sinkage = z0, compaction_resistance = b * k * z0 ^ (n + 1) / (n + 1),
           contact_angle = math.acos(1 - z0 / r) }
end

return M
