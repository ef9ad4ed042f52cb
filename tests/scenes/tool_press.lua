-- A plate (a mesh file) presses a small granular bed: down at constant speed,
-- then a servo holds a force, then it lifts off as a function of time. Run by
-- test_scene_tools.cpp; its asserts check the tool bindings from the Lua side.
local p = firn.params { mesh = "../data/meshes/plate.obj", scale = 0.1, force = 0.05 }
local soft = firn.material { name = "soft ice", density = 917, young = 1e8, poisson = 0.3,
                             friction = 0.4, restitution = 0.3 }
local steel = firn.material { name = "steel", density = 7800, young = 2e9, poisson = 0.3,
                              friction = 0.3, restitution = 0.3 }
local sim = firn.simulation { timestep = 2e-6, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
local r = 1e-3
sim:lattice { min = { -4e-3, -4e-3, r + 1e-4 }, max = { 4e-3, 4e-3, r + 4.3e-3 }, spacing = 2.1e-3, radius = r,
              material = soft, jitter = 0.02 }
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = steel }
for _, n in ipairs { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 } } do
  sim:plane { point = { -6e-3 * n[1], -6e-3 * n[2], 0 }, normal = n, material = steel }
end
sim:run { time = 0.02 }  -- settle

-- The 0.1 m plate.obj scaled to 10 mm, placed 1 mm above the bed's top layer.
local plate = sim:tool { mesh = p.mesh, scale = p.scale, at = { 0, 0, 8.5e-3 }, material = steel, name = "plate",
                         stages = {
                           { name = "approach", duration = 0.02, velocity = { 0, 0, -0.1 } },
                           { name = "hold", duration = 0.02,
                             servo = { axis = { 0, 0, -1 }, force = p.force, max_speed = 0.1 } },
                           { name = "lift", velocity = function(t) return { 0, 0, 0.05 } end },
                         } }
assert(plate:name() == "plate" and plate:stage() == "approach")
sim:output { every = 0.01 }
sim:record { file = "press.csv", every = 2e-3,
             columns = { "time", "plate.fz", "plate.z", "plate.vz", "contacts",
                         { "plate_mean_fz", function() return plate:mean_force()[3] end } } }
local stages_seen = {}
sim:every { interval = 1e-3, call = function() stages_seen[plate:stage()] = true end }
sim:run { time = 0.04 }
assert(stages_seen.approach and stages_seen.hold, "the plate went through its stages")
firn.result("hold_force", plate:force()[3], "N", "the servo's target " .. p.force .. " N")
sim:run { time = 0.005 }
assert(plate:stage() == "lift" and plate:velocity()[3] > 0)
firn.result("plate_z", plate:position()[3], "m")
