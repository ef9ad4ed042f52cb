-- lib.terramechanics against closed forms: the load integral for n = 1 (exact), the parabola limit
-- for n = 0.5, 1 and 2 at small sinkage, Bekker's closed form there for n = 1, the compaction
-- resistance, and the refusal of a wheel that sinks to its axle. Any miss is an error (exit 1).
local terra = require "lib.terramechanics"
local check = require "lib.check"
local r, b = 0.3, 0.2
-- n = 1: W = b k R^2 (theta0 / 2 - sin(2 theta0) / 4).
local k1, z = 2e5, 0.05
local t0 = math.acos(1 - z / r)
check("load_n1", terra.load_at(z, r, b, k1, 1), b * k1 * r * r * (t0 / 2 - math.sin(2 * t0) / 4), 1e-9)
-- Small sinkage (z0 = R / 1000), where the circle is the parabola z = z0 - x^2 / D: the load is
-- b k z0^n sqrt(D z0) B(n), B(n) = int_0^1 (1 - u^2)^n du = pi / 4, 2 / 3 and 8 / 15 for n = 0.5, 1, 2.
for n, beta in pairs { [0.5] = math.pi / 4, [1.0] = 2 / 3, [2.0] = 8 / 15 } do
  local k, z0 = 1e6, r / 1000
  check("parabola_n" .. n, terra.load_at(z0, r, b, k, n), b * k * z0 ^ n * math.sqrt(2 * r * z0) * beta, 2e-3)
end
-- Bekker's closed form, exact in that limit for n = 1: z0 = (3 W / ((3 - n) b k sqrt(D)))^(2 / (2n + 1)).
local k, load = 1e6, 1.0
local w = terra.rigid_wheel { load = load, radius = r, width = b, k = k, n = 1 }
check("sinkage_closed_form_n1", w.sinkage, (3 * load / (2 * b * k * math.sqrt(2 * r))) ^ (2 / 3), 2e-3)
check("load_back", terra.load_at(w.sinkage, r, b, k, 1), load, 1e-9)
check("compaction", w.compaction_resistance, b * k * w.sinkage ^ 2 / 2, 1e-12)
local ok, message = pcall(terra.rigid_wheel, { load = 1e9, radius = r, width = b, k = 1e3, n = 1 })
if ok or not tostring(message):find("sinks to its axle", 1, true) then
  error("a wheel that sinks to its axle was not refused: " .. tostring(message))
end
firn.result("checks_passed", 1, "-")
