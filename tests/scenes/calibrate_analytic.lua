-- A scene for `firn calibrate` (tests/calibrate.cmake) whose result is an analytic function of
-- its parameter x, known exactly; it simulates nothing, so a run takes a fraction of a second.
--   shape = cubic: value = x^3 + x kPa, monotone (10 kPa at x = 2)
--           bump:  value = x + 2 exp(-((x - 0.5) / 0.1)^2) kPa, a bump in the middle of [0, 1]
--   noise = 0: adds noise x n(seed) kPa, n(seed) a fixed pseudo-random number per seed (the
--           table below, repeated after 8): a smooth curve per seed, as a packing seed gives.
--           Over seeds 1..8 the mean of n is 0.0625 and its sample standard deviation 1.1575.
--   fail_above = inf: a run with x above this fails (a scene error), to test a failed run
local p = firn.params { x = 1.0, shape = "cubic", noise = 0.0, seed = 1, fail_above = math.huge }
if p.x > p.fail_above then error(string.format("x = %g is above fail_above = %g", p.x, p.fail_above)) end
local n = ({ 0.9, -1.3, 0.4, 1.7, -0.6, -0.2, 1.1, -1.5 })[(p.seed - 1) % 8 + 1]
local value
if p.shape == "cubic" then
  value = p.x ^ 3 + p.x
elseif p.shape == "bump" then
  value = p.x + 2 * math.exp(-((p.x - 0.5) / 0.1) ^ 2)
else
  error("shape must be cubic or bump, got '" .. p.shape .. "'")
end
firn.result("value", value + p.noise * n, "kPa", "x^3 + x")
firn.result("x_squared", p.x ^ 2, "-")
