-- Elementary contacts, for the code-to-code comparison with LIGGGHTS 3.8 (scripts/code_to_code.sh,
-- docs/validation.md "Code to code"): the same spheres, materials, law and step as the LIGGGHTS input
-- the script writes, one case at a time, no bonds. 1 mm ice spheres (917 kg/m^3, Poisson 0.3,
-- friction 0.3, rolling friction 0.2), Hertz-Mindlin with tangential history.
--
-- Parameters (--set key=value):
--   case = collision | oblique | rolling
--     collision: two spheres head on at 0.5 m/s each, the first spinning at 50 rad/s about z (the
--                spin's friction turns both); E = 90 MPa, restitution 0.5, no gravity, 2e-3 s
--     oblique:   a sphere onto a floor at (0.5, 0, -0.5) m/s with backspin -100 rad/s about y;
--                E = 90 MPa, restitution 0.5, no gravity, 2e-3 s
--     rolling:   a sphere rolling without slip at 0.1 m/s on a floor under gravity, slowed by the
--                rolling resistance alone; E = 9 MPa, restitution 0.5, 0.05 s
--   rolling_model = epsd2 | epsd | cdt: the rolling resistance (docs/model.md)
--   plate = false: the floor as a meshed plate (sim:tool) instead of a plane wall (oblique, rolling)
-- Prints: the first sphere's velocity and angular velocity (and position for rolling) at the end,
-- as results named like x, vx, wy (m, m/s, rad/s).
local p = firn.params { case = "collision", rolling_model = "epsd2", plate = false }
local cases = {
  collision = { young = 9e7, dt = 1e-7, time = 2e-3, gravity = 0 },
  oblique = { young = 9e7, dt = 1e-7, time = 2e-3, gravity = 0 },
  rolling = { young = 9e6, dt = 1e-6, time = 0.05, gravity = 9.81 },
}
local c = cases[p.case]
if not c then error("case must be collision, oblique or rolling, got '" .. p.case .. "'") end
local ice = firn.material { name = "ice", density = 917, young = c.young, poisson = 0.3, friction = 0.3,
                            restitution = 0.5, rolling_friction = 0.2 }
local sim = firn.simulation { timestep = c.dt, gravity = { 0, 0, -c.gravity }, contact = "hertz_mindlin",
                              contact_options = { rolling = p.rolling_model }, skin = 2e-4, sort_every = 0 }
local r = 0.5e-3
local first
if p.case == "collision" then
  first = sim:particles { positions = { { -0.6e-3, 0, 0 } }, radius = r, material = ice, velocity = { 0.5, 0, 0 },
                          angular_velocity = { 0, 0, 50 } }
  sim:particles { positions = { { 0.6e-3, 0, 0 } }, radius = r, material = ice, velocity = { -0.5, 0, 0 } }
else
  local start = p.case == "oblique" and { 0, 0, 0.6e-3 } or { 0, 0, r }
  local v = p.case == "oblique" and { 0.5, 0, -0.5 } or { 0.1, 0, 0 }
  local w = p.case == "oblique" and { 0, -100, 0 } or { 0, 0.1 / r, 0 }
  first = sim:particles { positions = { start }, radius = r, material = ice, velocity = v, angular_velocity = w }
  if p.plate then
    sim:tool { mesh = "../resources/meshes/compression_plate.stl", scale = 0.001, material = ice, name = "plate",
               at = { 0, 0, -0.002 } }
  else
    sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
  end
end
sim:run { time = c.time }
local q = sim:particle(first.first)
local names = { "x", "y", "z" }
for a = 1, 3 do
  firn.result("v" .. names[a], q.velocity[a], "m/s")
  firn.result("w" .. names[a], q.angular_velocity[a], "rad/s")
end
if p.case == "rolling" then firn.result("x", q.position[1], "m") end
