-- One rank fails mid-run (tests/mpi/refusals.cmake): under mpirun -np 2, rank 1's callback raises
-- an error after `fail_at` s; the job must end with rank 1's message, not hang, and keep the
-- checkpoints written before (--checkpoint-every). As one process it runs to the end.
local p = firn.params { fail_at = 2e-4 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
local ice = firn.material { name = "ice", density = 917, young = 9e7, poisson = 0.3, friction = 0.3, restitution = 0.5 }
local positions = {}
for i = 0, 9 do
  for j = 0, 9 do positions[#positions + 1] = { i * 2.2e-3, j * 2.2e-3, 0 } end
end
sim:particles { positions = positions, radius = 1e-3, material = ice }
sim:every { interval = 1e-5, call = function()
  if firn.rank() == 1 and sim:time() >= p.fail_at then error("rank 1 fails on purpose at t = " .. sim:time()) end
end }
sim:run { time = 4e-4 }
firn.result("time", sim:time(), "s")
