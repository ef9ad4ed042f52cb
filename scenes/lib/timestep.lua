-- The time step of the paper's scenes, shared by compression.lua, direct_shear.lua and
-- angle_of_repose.lua:
--
--   local timestep = dofile(here .. "lib/timestep.lua")
--   local sim = firn.simulation { ..., timestep = ts.timestep, timestep_fraction = ts.timestep_fraction }
--     with ts = timestep(p, level)
--
-- `p.dt` > 0 gives that step (s); else `p.fraction` > 0 gives that fraction of the critical step,
-- which firn takes from the particles and bonds made before the first output, record or run
-- (Rayleigh, contact and bond limits: docs/model.md, "Time step"); else the fidelity's `level.dt`
-- or `level.fraction`. The run's first line prints the step, its fraction and which limit set it.
return function(p, level)
  if p.dt < 0 or p.fraction < 0 then
    error(("dt and fraction must be >= 0 (0: the fidelity's step), got dt = %g, fraction = %g"):format(p.dt, p.fraction))
  end
  if p.dt > 0 then return { timestep = p.dt } end
  if p.fraction > 0 then return { timestep_fraction = p.fraction } end
  if level.dt then return { timestep = level.dt } end
  return { timestep_fraction = level.fraction }
end
