-- A small bonded snow sample (262 spheres, 733 bonds) crushed by a fast plate:
-- bonds break, and the bond series must show them (broken flag, break time). The step is
-- half the critical one, which the bonds set (timestep_fraction).
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2,
                            rolling_friction = 0.2 }
local sim = firn.simulation { timestep_fraction = 0.5, gravity = {0, 0, -9.81}, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd" } }
local snow = sim:pack { region = firn.cylinder { base = {0, 0, 0}, radius = 0.005, height = 0.004 },
                        diameter = 1e-3, density = 400, material = ice, seed = 1 }
sim:bond { particles = snow, ratio = 0.2 }
sim:plane { point = {0, 0, 0}, normal = {0, 0, 1}, material = ice, name = "floor" }
sim:plane { point = {0, 0, 0.004}, normal = {0, 0, -1}, material = ice, velocity = {0, 0, -0.5}, name = "plate" }
sim:output { every = 2e-4 }
sim:record { every = 1e-5, columns = { "time", "bonds_intact", "bonds_broken" } }
sim:run { time = 1e-3 }
firn.result("time_step_fraction", sim:time_step().fraction, "-")
