-- The fidelity levels of a scene, picked in one place for every scene that has them:
--
--   local fidelity = require "lib.fidelity"
--   local level = fidelity.choose(p, levels, { "speed", "hold" })
--
-- `levels` maps each fidelity (smoke, fast, paper) to its settings; p.fidelity (a firn.params
-- key) picks one. Each key named in `overrides` is a parameter of the same name where 0 means
-- "the fidelity's": a value > 0 replaces the level's, a negative one is an error. The chosen level
-- is a copy, so the table stays as the scene wrote it. Errors name the scene's line.
local M = {}

local order = { "smoke", "fast", "paper" }

--- "smoke, fast or paper": the names of `levels`, in that order, then any others sorted.
local function names_of(levels)
  local names, seen = {}, {}
  for _, name in ipairs(order) do
    if levels[name] then names[#names + 1] = name; seen[name] = true end
  end
  local others = {}
  for name in pairs(levels) do
    if not seen[name] then others[#others + 1] = name end
  end
  table.sort(others)
  for _, name in ipairs(others) do names[#names + 1] = name end
  if #names == 1 then return names[1] end
  return table.concat(names, ", ", 1, #names - 1) .. " or " .. names[#names]
end

function M.choose(p, levels, overrides)
  local level = levels[p.fidelity]
  if not level then
    error(("fidelity must be %s, got '%s'"):format(names_of(levels), tostring(p.fidelity)), 2)
  end
  local chosen = {}
  for key, value in pairs(level) do chosen[key] = value end
  for _, key in ipairs(overrides or {}) do
    if p[key] < 0 then error(("%s must be >= 0 (0: the fidelity's), got %s"):format(key, p[key]), 2) end
    if p[key] > 0 then chosen[key] = p[key] end
  end
  return chosen
end

--- Each of `keys` must be a parameter > 0: "velocity must be > 0 (m/s), got -1".
function M.positive(p, keys, units)
  for _, key in ipairs(keys) do
    if not (p[key] > 0) then
      local unit = units and units[key]
      error(("%s must be > 0%s, got %s"):format(key, unit and (" (" .. unit .. ")") or "", tostring(p[key])), 2)
    end
  end
end

return M
