-- Two equal spheres fly apart at 0.05 m/s each, held by one bond of the out-of-tree example
-- bond law (a linear normal spring, k = kn A, that breaks at its tensile strength). Energy says
-- what is left of their relative speed u0 once it breaks at the force F = sigma_c A:
-- u = sqrt(u0^2 - F^2 / (k mu)), mu = m / 2 the reduced mass.
local ice = firn.material { density = 917, young = 1e9, poisson = 0.3, friction = 0, restitution = 0.5 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
local r, v0 = 5e-4, 0.05
local a = sim:particles { positions = { { -6e-4, 0, 0 } }, radius = r, material = ice, velocity = { -v0, 0, 0 } }
sim:particles { positions = { { 6e-4, 0, 0 } }, radius = r, material = ice, velocity = { v0, 0, 0 } }
local kn, ratio, strength = 1e10, 0.5, 5e3
local made = sim:bond { particles = { first = a.first, count = 2 }, distance = 1.3, ratio = ratio, stiffness = kn, strength = strength,
                        law = "example_tension_bond" }
assert(made == 1, "one bond expected, made " .. made)
sim:run { time = 1e-4 }
local area = math.pi * (ratio * r) ^ 2
local k, mu = kn * area, 0.5 * 917 * 4 / 3 * math.pi * r ^ 3
local u0, f = 2 * v0, strength * area
local expected = math.sqrt(u0 ^ 2 - f ^ 2 / (k * mu))
local u = sim:particle(2).velocity[1] - sim:particle(1).velocity[1]
firn.result("bond_speed_ratio", u / expected, "-", "1: the energy the bond took before it broke")
