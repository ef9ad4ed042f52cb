-- The time step of the bonded ice scenes for the speed-accuracy trade (docs/speed-accuracy.md),
-- shared by compression.lua and direct_shear.lua:
--
--   local timestep = dofile(here .. "lib/timestep.lua")
--   local dt = timestep { dt = p.dt, fraction = p.fraction, young = E, poisson = 0.3, density = 917,
--                         diameter = 1e-3 }
--
-- returns `dt` when `fraction` <= 0, else `fraction` x the Rayleigh step of spheres of that
-- diameter and material (docs/model.md, "Time step"), which is the limit of these samples (the
-- run's first line prints the critical step firn checked and which limit set it).
return function(o)
  if o.fraction <= 0 then return o.dt end
  local shear_modulus = o.young / (2 * (1 + o.poisson))
  local rayleigh = math.pi * (o.diameter / 2) * math.sqrt(o.density / shear_modulus) / (0.1631 * o.poisson + 0.8766)
  return o.fraction * rayleigh
end
