-- firn.rank() and firn.ranks(): 0 and 1 as one process; under mpirun -np 2 rank 0 prints
-- ranks = 2 (tests/mpi/refusals.cmake), and the sum over the ranks of each rank's number is 1.
local sim = firn.simulation { timestep = 1e-6, contact = "hertz_mindlin" }
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.5 }
sim:particles { positions = { { 0, 0, 0 }, { 3e-3, 0, 0 } }, radius = 1e-3, material = ice }
sim:run { steps = 10 }
firn.result("ranks", firn.ranks(), "-")
firn.result("rank", firn.rank(), "-", "only rank 0 prints")
