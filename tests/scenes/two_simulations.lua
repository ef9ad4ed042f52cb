-- Two simulations in one scene, with different contact laws: each writes its own files.
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
for n, law in ipairs { "hertz_mindlin", "linear_spring_dashpot" } do
  local sim = firn.simulation { timestep = 1e-7, contact = law }
  sim:particles { positions = { { 0, 0, 0 } }, radius = 1e-3, material = ice }
  sim:output { every = 1e-6 }
  sim:record { every = 1e-6, columns = { "time" } }
  sim:run { steps = 10 }
  firn.result("steps_" .. n, sim:step_count(), "-")
end
