-- The heap's angle of another code's heap, with angle_of_repose.lua's own measurement
-- (scenes/lib/heap.lua): the spheres' final centres and radii from a CSV file (x, y, z, radius in
-- metres, the pedestal's top at z = 0 and its axis at x = y = 0), nothing stepped. Used by
-- scripts/code_to_code_heap.sh to measure LIGGGHTS's heap as Firn's is measured.
--
-- Parameters (--set key=value):
--   packing = "": the CSV file (relative to the working directory)
--   scale = 0.5: the pedestal's scale, as angle_of_repose.lua's fidelities have it (fast: 0.5)
--   radius = 0.5e-3: the spheres' radius (m; the bins are a diameter wide)
--   fit_from = 0.4, fit_to = 0.9: the fitted part of the flank, as fractions of the pedestal radius
-- Prints: result angle_of_repose (deg) and its spread over the 6 sectors, heap_particles, heap_height.
local p = firn.params { packing = "", scale = 0.5, radius = 0.5e-3, fit_from = 0.4, fit_to = 0.9 }
if p.packing == "" then error("give the heap's CSV file: --set packing=FILE") end
local ice = firn.material { name = "ice", density = 917, young = 9e6, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-6, contact = "hertz_mindlin", start_overlap = 1e9 }
sim:read_packing { file = p.packing, material = ice }
local heap = require "lib.heap"
local m = heap.measure(sim, { pedestal_radius = 0.025 * p.scale, pedestal_height = 0.020 * p.scale, radius = p.radius,
                              fit_from = p.fit_from, fit_to = p.fit_to, verbose = true })
firn.result("angle_of_repose", m.mean, "deg", "Firn's heap measured the same way: docs/validation.md, \"Code to code\"")
firn.result("angle_of_repose_spread", m.spread, "deg", "", true)
firn.result("heap_particles", m.on_pedestal, "-", "")
firn.result("heap_height", m.height, "m", "")
