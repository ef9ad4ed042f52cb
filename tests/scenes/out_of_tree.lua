-- Two equal spheres meet head-on under the out-of-tree example law (linear
-- spring, no damping): the moving one stops and the other leaves with its speed.
local soft = firn.material { density = 917, young = 1e7, poisson = 0.3, friction = 0, restitution = 1 }
local sim = firn.simulation { timestep = 1e-6, contact = "example_linear", contact_options = { stiffness = 1e4 } }
sim:particles { positions = { {-0.0006, 0, 0} }, radius = 5e-4, material = soft, velocity = {0.1, 0, 0} }
sim:particles { positions = { {0.0006, 0, 0} }, radius = 5e-4, material = soft }
sim:run { time = 0.005 }
firn.result("speed_transfer", sim:particle(2).velocity[1] / 0.1, "-", "1 for an undamped spring")
