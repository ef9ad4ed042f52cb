-- an error inside a sim:every callback while sim:run steps (line 8).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:particles { positions = { { 0, 0, 0 } }, radius = 1e-3, material = ice }
sim:every {
  interval = 1e-6,
  call = function(s)
    if s:step_count() >= 20 then error("callback gave up at step " .. s:step_count()) end
  end }
sim:run { steps = 100 }
