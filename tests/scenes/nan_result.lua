-- A result that is not a number fails the run (exit status 1) unless the scene says NaN is
-- expected (firn.result's fifth argument); --set big=true asks for a sphere of 1e200 m, which
-- the schema's physical bounds refuse.
local p = firn.params { expected = false, big = false }
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.5 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:particles { positions = { { 0, 0, 0 } }, radius = p.big and 1e200 or 5e-4, material = ice }
sim:run { steps = 10 }
firn.result("empty_mean", 0 / 0, "-", "the mean of nothing", p.expected)
