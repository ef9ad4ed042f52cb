-- firn.snow: the paper's snow types and its sintering power law (run by test_scene_tools.cpp).
local r = firn.snow.rounded { sintering_hours = 1000 / 60 }
assert(r.density == 350 and r.rolling_friction == 0.3 and math.abs(r.bond_ratio - 0.3) < 1e-12)
local f = firn.snow.faceted { sintering_hours = 100 }
assert(f.density == 400 and f.rolling_friction == 0.2 and math.abs(f.bond_ratio - 0.3) < 1e-12)
-- Power laws: doubling the time multiplies the ratio by 2^0.15 (rounded) and 2^0.2 (faceted).
assert(math.abs(firn.snow.rounded { sintering_hours = 2 }.bond_ratio / firn.snow.rounded { sintering_hours = 1 }.bond_ratio - 2 ^ 0.15) < 1e-12)
assert(math.abs(firn.snow.faceted { sintering_hours = 2 }.bond_ratio / firn.snow.faceted { sintering_hours = 1 }.bond_ratio - 2 ^ 0.2) < 1e-12)
assert(firn.snow.crushed_ice {}.density == 500 and firn.snow.faceted { density = 380 }.density == 380)
-- Coarse-grained snow: the same snow in 3 mm grains (only the diameter changes, docs/model.md).
local coarse = firn.snow.rounded { sintering_hours = 16, grain_diameter = 3e-3 }
local fine = firn.snow.rounded { sintering_hours = 16 }
assert(coarse.grain_diameter == 3e-3 and math.abs(coarse.coarse_graining - 3) < 1e-12 and fine.grain_diameter == 1e-3)
assert(coarse.density == fine.density and coarse.bond_ratio == fine.bond_ratio)
assert(not pcall(firn.snow.rounded, { grain_diameter = 0.05 }))
firn.result("rounded_2min", firn.snow.rounded { sintering_hours = 2 / 60 }.bond_ratio, "-", "0.1 (Fig. 5)")
firn.result("rounded_16h", firn.snow.rounded { sintering_hours = 16 }.bond_ratio, "-")
firn.snow.rounded { sintering_hour = 16 }  -- misspelt: must fail naming this line
