-- docs/troubleshooting.md: a callback using a global that was never set (a misspelt local).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:particles { positions = { { 0, 0, 0 } }, radius = 1e-3, material = ice }
local phse = 1
sim:every { interval = 2e-6, call = function(s)
  if s:step_count() >= 20 then
    phase = phase + 1
  end
end }
sim:run { steps = 100 }
