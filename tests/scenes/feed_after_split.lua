-- A scene that adds particles itself after the run was split over MPI ranks (tests/mpi/refusals.cmake):
-- refused on every rank, with a message; as one process it runs.
local sim = firn.simulation { timestep = 1e-6, contact = "hertz_mindlin", gravity = { 0, 0, -9.81 } }
local ice = firn.material { name = "ice", density = 917, young = 9e7, poisson = 0.3, friction = 0.3, restitution = 0.5 }
sim:particles { positions = { { 0, 0, 0 }, { 3e-3, 0, 0 } }, radius = 1e-3, material = ice }
sim:run { steps = 10 }
sim:particles { positions = { { 0, 0, 5e-3 } }, radius = 1e-3, material = ice }
sim:run { steps = 10 }
firn.result("particles", sim:particle_count(), "-")
