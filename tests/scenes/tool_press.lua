-- A plate (a mesh file) presses a small granular bed: down at constant speed,
-- then a servo holds a force, then it lifts off as a function of time. Run by
-- test_scene_tools.cpp; its asserts check the tool bindings from the Lua side.
local p = firn.params { mesh = "../data/meshes/plate.obj", scale = 0.1, force = 0.05, bed_density = 370 }
local soft = firn.material { name = "soft ice", density = 917, young = 1e8, poisson = 0.3,
                             friction = 0.4, restitution = 0.3 }
local steel = firn.material { name = "steel", density = 7800, young = 2e9, poisson = 0.3,
                              friction = 0.3, restitution = 0.3 }
local sim = firn.simulation { timestep = 2e-6, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
local r = 1e-3
-- A random deposited packing: a cubic lattice would buckle under the plate.
local bed = sim:pack { region = firn.box { min = { -6e-3, -6e-3, 0 }, max = { 6e-3, 6e-3, 6e-3 } }, diameter = 2 * r,
                       density = p.bed_density, material = soft, seed = 2 }
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = steel }
for _, n in ipairs { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 } } do
  sim:plane { point = { -6e-3 * n[1], -6e-3 * n[2], 0 }, normal = n, material = steel }
end
sim:run { time = 0.02 }  -- settle

-- The 0.1 m plate.obj scaled to 10 mm, placed 0.5 mm above the bed.
local top = 0
for k = 1, sim:particle_count() do
  local q = sim:particle(k)
  top = math.max(top, q.position[3] + q.radius)
end
local plate = sim:tool { mesh = p.mesh, scale = p.scale, at = { 0, 0, top + 5e-4 }, material = steel, name = "plate",
                         stages = {
                           { name = "approach", duration = 0.005, velocity = { 0, 0, -0.1 } },
                           { name = "hold", duration = 0.06,
                             servo = { axis = { 0, 0, -1 }, force = p.force, max_speed = 0.1 } },
                           { name = "lift", velocity = function(t) return { 0, 0, 0.05 } end },
                         } }
assert(plate:name() == "plate" and plate:stage() == "approach")
sim:output { every = 0.01 }
sim:record { file = "press.csv", every = 2e-3,
             columns = { "time", "plate.fz", "plate.z", "plate.vz", "contacts",
                         { "plate_mean_fz", function()
                           -- tool:mean_force restarts its interval at each call: this column is its one caller.
                           local fz = plate:mean_force()[3]
                           if sim:time() > 0.0755 and sim:time() < 0.0855 then
                             hold_sum, hold_rows = hold_sum + fz, hold_rows + 1
                           end
                           return fz
                         end, "N" } } }
local stages_seen = {}
hold_sum, hold_rows = 0, 0
sim:every { interval = 1e-3, call = function() stages_seen[plate:stage()] = true end }
sim:run { time = 0.065 }  -- approach and hold
assert(stages_seen.approach and stages_seen.hold, "the plate went through its stages")
firn.result("hold_force", hold_sum / hold_rows, "N", "the servo's target " .. p.force .. " N, mean of the last 10 ms")
sim:run { time = 0.005 }
assert(plate:stage() == "lift" and plate:velocity()[3] > 0)
firn.result("plate_z", plate:position()[3], "m")
local box = plate:bounds()
-- assimp reads coordinates as floats: 0.05 becomes 0.0500000007.
assert(math.abs(box.max[1] - box.min[1] - 0.01) < 1e-9 and math.abs(box.max[3] - plate:position()[3]) < 1e-12)
local force, torque, steps = plate:mean_force()
assert(#force == 3 and #torque == 3 and math.type(steps) == "integer" and steps >= 0)  -- 0: the record just read it
