-- an error inside a record column's function at its first row (line 6), before any file is written.
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:particles { positions = { { 0, 0, 0 } }, radius = 1e-3, material = ice }
sim:record { file = "bad.csv", every = 1e-6, columns = { "time", { "odd", function()
  if sim:step_count() >= 0 then error("column gave up") end return 0 end } } }
sim:run { steps = 100 }
