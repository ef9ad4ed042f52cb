-- A scene outside scenes/ loads Firn's scene modules with require (package.path: the scene's folder,
-- then Firn's scenes/): lib.fidelity picks a level and applies a --set override.
local fidelity = require "lib.fidelity"
local p = firn.params { fidelity = "smoke", speed = 0.0 }
local level = fidelity.choose(p, { smoke = { speed = 1 }, fast = { speed = 2 } }, { "speed" })
firn.result("speed", level.speed, "m/s")
