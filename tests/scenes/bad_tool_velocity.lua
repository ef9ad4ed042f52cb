-- A tool whose Lua velocity function fails during the run, at t > 0 (issue: exceptions must
-- not cross the solver's threads). p.fail picks how: "error" raises a Lua error, "nan"
-- returns a non-finite velocity. The run must end with exit status 1 and a message naming
-- the function's file and line and the simulated time, with the outputs written so far intact.
local p = firn.params { fail = "error", at = 2e-4 }
local ice = firn.material { density = 917, young = 1e8, poisson = 0.3, friction = 0.3, restitution = 0.3 }
local sim = firn.simulation { timestep = 2e-6, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:pack { region = firn.box { min = { -3e-3, -3e-3, 0 }, max = { 3e-3, 3e-3, 3e-3 } }, diameter = 1e-3,
           density = 300, material = ice, seed = 1 }
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:tool { mesh = "../data/meshes/plate.obj", scale = 0.05, at = { 0, 0, 4e-3 }, material = ice, name = "plate",
           velocity = function(t)
             if t > p.at then
               if p.fail == "nan" then return { 0, 0, 0 / 0 } end
               error("the plate's velocity failed on purpose")
             end
             return { 0, 0, -0.01 }
           end }
sim:output { every = 1e-4 }
sim:run { time = 1e-3 }
