-- Snow types of the paper (Theile et al.; its Tables 2 and 3 and Fig. 6), loaded as firn.snow:
--   local snow = firn.snow.rounded { sintering_hours = 16 }
--   snow.density, snow.rolling_friction, snow.bond_ratio, snow.sintering_hours, snow.name, and
--   snow.grain_diameter (m) with snow.coarse_graining (grain_diameter / 1 mm)
-- The bond ratio (bond radius / particle radius, the paper's "relative bond size") follows the
-- paper's power law of the sintering time t, through its fitted points (Fig. 5 and 6):
--   rounded:  ratio = 0.3 (t / 16.7 h)^0.15  (0.3 at 1000 min; 0.12 at 2 min, where the paper fit 0.1)
--   faceted:  ratio = 0.3 (t / 100 h)^0.2    ("faceted snow which sintered for 100 hours: 0.3")
--   crushed ice: the paper gives no fit; the faceted law is assumed (angular grains), so its 3 h and
--   25 h samples get 0.15 and 0.23.
-- Densities: rounded 350 and faceted 400 kg/m3 (unconfined compression, Table 3; the angle of repose
-- used 370 and 400, unbonded), crushed ice 500 (3 h) or 300 (25 h) (direct shear). Rolling friction:
-- 0.3 rounded, 0.2 faceted (angle of repose fit); 0.2 for crushed ice (the better of the paper's 0.2
-- and 0.3 in its direct shear runs). Any field may be overridden: firn.snow.faceted { density = 380 }.
-- Grain size: the paper's grains are 1 mm; grain_diameter = D gives the same snow in grains of D
-- (coarse-grained, docs/model.md "Coarse-grained snow"): the parallel bond and Hertz contact are
-- scale-free at fixed density, bond ratio, moduli, strengths and coefficients, so only the diameter
-- changes. It is measured, and where it stops holding (too few grains across), in
-- docs/speed-accuracy.md, "The grain size".
local presets = {
  rounded = { density = 350, rolling_friction = 0.3, ratio_at = 0.3, hours_at = 1000 / 60, exponent = 0.15,
              sintering_hours = 1000 / 60 },
  faceted = { density = 400, rolling_friction = 0.2, ratio_at = 0.3, hours_at = 100, exponent = 0.2,
              sintering_hours = 100 },
  crushed_ice = { density = 500, rolling_friction = 0.2, ratio_at = 0.3, hours_at = 100, exponent = 0.2,
                  sintering_hours = 3 },
}
local keys = { sintering_hours = true, density = true, rolling_friction = true, bond_ratio = true,
               grain_diameter = true }

local snow = {}
for name, preset in pairs(presets) do
  snow[name] = function(options)
    options = options or {}
    if type(options) ~= "table" then
      error(("firn.snow.%s: expects a table { sintering_hours = ..., ... }, got a %s"):format(name, type(options)), 2)
    end
    for key in pairs(options) do
      if not keys[key] then
        error(("firn.snow.%s: unknown key '%s' (known: sintering_hours, density, rolling_friction, bond_ratio, "
               .. "grain_diameter)")
              :format(name, tostring(key)), 2)
      end
    end
    local hours = options.sintering_hours or preset.sintering_hours
    if type(hours) ~= "number" or not (hours > 0) then
      error(("firn.snow.%s: key 'sintering_hours' must be a number > 0 (h)"):format(name), 2)
    end
    local ratio = options.bond_ratio or preset.ratio_at * (hours / preset.hours_at) ^ preset.exponent
    local grain = options.grain_diameter or 1e-3
    if type(grain) ~= "number" or not (grain > 0 and grain <= 0.02) then
      error(("firn.snow.%s: key 'grain_diameter' must be a number in (0, 0.02] m (1 mm: the paper's grains; "
             .. "up to 20 times coarser)"):format(name), 2)
    end
    return { name = name, density = options.density or preset.density,
             rolling_friction = options.rolling_friction or preset.rolling_friction,
             sintering_hours = hours, bond_ratio = math.min(ratio, 1.0),
             grain_diameter = grain, coarse_graining = grain / 1e-3 }
  end
end
return snow
