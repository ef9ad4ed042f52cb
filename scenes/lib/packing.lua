-- sim:pack where a region may not reach the target density (a thin box, a narrow strip, walls that
-- lower it): shared by direct_shear.lua and blade.lua.
--
--   local packing = require "lib.packing"
--   local group = packing.pack_or_densest(sim, request, "in this strip")
--
-- Packs `request` (sim:pack's table). If the region stays below request.density and `where` is given,
-- packs at 0.99 x the density it reached instead and prints
--   note: 500 kg/m3 is out of reach WHERE; packing at 473 kg/m3 instead
-- (the group's target_density is then that density); without `where`, or on any other error, the
-- error stands as sim:pack raised it.
local M = {}

function M.pack_or_densest(sim, request, where)
  local ok, group = pcall(sim.pack, sim, request)
  if ok then return group end
  local reached = tonumber(tostring(group):match("above the ([%d.]+) kg/m3 the [a-z]+ reached"))
  if not reached or not where then error(group, 0) end
  print(("note: %.0f kg/m3 is out of reach %s; packing at %.0f kg/m3 instead"):format(request.density, where,
                                                                                      0.99 * reached))
  local densest = {}
  for key, value in pairs(request) do densest[key] = value end
  densest.density = 0.99 * reached
  return sim:pack(densest)
end

return M
