-- Any tool into a block of snow: a user's mesh (any format sim:tool reads) is pushed at constant
-- speed along a direction into a block of sintered snow (bonded 1 mm ice spheres) lying on a rigid
-- floor, gravity on. Records the force the tool exerts on the snow along the direction against the
-- tool's displacement, and prints the peak and the mean of that force.
--
--   build/bin/firn run scenes/custom_tool.lua --set mesh=my_tool.stl --set scale=0.001 \
--       --set velocity=0.5 --set direction=-z
--
-- Placement (at = "auto"): the tool is centred on the block across the direction and starts with
--   its foremost point (along the direction) 0.2 mm before the block's first face. "auto" reads the
--   mesh's vertices itself, so it works for STL (binary or ASCII) and OBJ files; for other formats
--   give at = "x,y,z" (where the mesh file's origin goes, m). The block spans x, y in [-a/2, a/2]
--   and z in [0, h] (a and h: the fidelity's), the floor is z = 0.
-- Backstop: the floor always; when the direction is mainly horizontal, also a wall on the block's
--   far side across the main axis of the direction, so that the block cannot slide away. Directions
--   mainly upward (+z) are refused: the block lies on the floor.
--
-- Parameters (--set key=value):
--   fidelity = smoke | fast | paper: what changes is only the block's size (and so the default
--              travel); the material and the bonds (Eb = 90 GPa) are the paper's at every level; the step is
--              0.5 x the critical one, which the stiff bonds set (7.3e-8 s at ratio 0.2; the paper: 1e-7 s).
--     paper: a 100 x 100 x 50 mm block (about 420,000 spheres, about 250,000 steps at 0.5 m/s:
--            hours on 2 cores). The default plate (60 mm) then indents the block.
--     fast:  a 24 x 24 x 12 mm block (about 5,800 spheres, 88,000 steps: minutes on 2 cores).
--     smoke: a 10 x 10 x 6 mm block (about 500 spheres, seconds; the test suite).
--   mesh = "../resources/meshes/compression_plate.stl": the tool's mesh file; a relative path is
--          looked up in the working directory, then next to this scene (so from scenes/, "../...")
--   scale = 0.001: factor on the file's coordinates (0.001: a mesh in millimetres)
--   rotate = "0,0,0": rotation of the scaled mesh about its origin, degrees about x, then y, then z
--   direction = "-z": the pushing direction: "+x", "-x", "+y", "-y", "-z" (or "x", ...), or three
--               components "dx,dy,dz" (normalised; spaces also separate)
--   velocity = 0.5: the tool's speed along the direction, m/s (> 0)
--   at = "auto": where the mesh's origin goes: "auto" (above) or "x,y,z" in m
--   travel = 0: the tool's travel, m (0: the 0.2 mm gap plus `push` of the block's size along the direction)
--   push = 0.25: the default travel past first contact, a fraction of the block's size along the direction
--   density = 400: snow density, kg/m3, within 250 - 570
--   ratio = 0.2: bond radius / particle radius (the paper: 0.05 - 0.5)
--   seed = 1: packing seed
--   every = 0: VTK frame interval, s (0: 20 frames)
-- Prints: result peak_force (N, the highest interval mean at a record row), mean_force (N, over the
--   travel after the gap is closed), final_displacement (m), and the packing's density.
-- Writes: custom_tool.csv (time_s, displacement_m along the direction, force_N: the tool's force on
--   the snow along the direction, mean over the row's interval, fx_N/fy_N/fz_N: the interval mean
--   force of the snow on the tool, bonds), particles.pvd, bonds.pvd, tool_tool.pvd.
local p = firn.params { fidelity = "smoke", mesh = "../resources/meshes/compression_plate.stl", scale = 0.001,
                        rotate = "0,0,0", direction = "-z", velocity = 0.5, at = "auto", travel = 0.0,
                        push = 0.25, density = 400.0, ratio = 0.2, seed = 1, every = 0.0 }

local levels = {
  smoke = { side = 0.010, height = 0.006 },
  fast = { side = 0.024, height = 0.012 },
  paper = { side = 0.100, height = 0.050 },
}
local fidelity = require "lib.fidelity"
local level = fidelity.choose(p, levels)
if p.density < 250 or p.density > 570 then
  error("density must be within 250 - 570 kg/m3 (sintered snow), got " .. p.density)
end
fidelity.positive(p, { "velocity", "scale" }, { velocity = "m/s, the speed along direction" })
if p.travel < 0 or not (p.push > 0) then error("travel must be >= 0 and push > 0") end

-- "a,b,c" or "a b c" -> {a, b, c}
local function three_numbers(text, what)
  local v = {}
  for word in tostring(text):gmatch("[^,%s]+") do v[#v + 1] = tonumber(word) end
  if #v ~= 3 or not (v[1] and v[2] and v[3]) then
    error(what .. " must be three numbers \"a,b,c\", got '" .. tostring(text) .. "'")
  end
  return v
end
local function dot(a, b) return a[1] * b[1] + a[2] * b[2] + a[3] * b[3] end

local axes = { x = { 1, 0, 0 }, y = { 0, 1, 0 }, z = { 0, 0, 1 } }
local d
do
  local sign, axis = tostring(p.direction):match("^%s*([+-]?)([xyz])%s*$")
  if axis then
    local k = sign == "-" and -1 or 1
    d = { k * axes[axis][1], k * axes[axis][2], k * axes[axis][3] }
  else
    d = three_numbers(p.direction, "direction (or +x, -x, +y, -y, -z)")
  end
  local n = math.sqrt(dot(d, d))
  if not (n > 0) then error("direction must not be the zero vector") end
  d = { d[1] / n, d[2] / n, d[3] / n }
end
if d[3] > math.max(math.abs(d[1]), math.abs(d[2])) then
  error("direction points mainly up (+z): the block lies on the floor; push down or sideways")
end
local rot_deg = three_numbers(p.rotate, "rotate")
local rotate = { math.rad(rot_deg[1]), math.rad(rot_deg[2]), math.rad(rot_deg[3]) }

-- The mesh's vertices, for the automatic placement: binary or ASCII STL, or OBJ.
local function find_file(name)
  local f = io.open(name, "rb")
  if f then return f end
  local here = debug.getinfo(1, "S").source:match("^@(.*[/\\])") or ""
  if name:sub(1, 1) ~= "/" then f = io.open(here .. name, "rb") end
  if not f then error("mesh: no file '" .. name .. "' in the working directory or next to the scene") end
  return f
end
local function mesh_vertices(name)
  local f = find_file(name)
  local data = f:read("a")
  f:close()
  local vertices = {}
  local lower = name:lower()
  if lower:match("%.stl$") then
    local count = #data >= 84 and string.unpack("<I4", data, 81) or -1
    if #data == 84 + 50 * count then                 -- binary STL
      for t = 0, count - 1 do
        for k = 0, 2 do
          local x, y, z = string.unpack("<fff", data, 84 + 50 * t + 12 + 12 * k + 1)
          vertices[#vertices + 1] = { x, y, z }
        end
      end
    else                                              -- ASCII STL
      for x, y, z in data:gmatch("vertex%s+(%S+)%s+(%S+)%s+(%S+)") do
        vertices[#vertices + 1] = { tonumber(x), tonumber(y), tonumber(z) }
      end
    end
  elseif lower:match("%.obj$") then
    for x, y, z in data:gmatch("\nv%s+(%S+)%s+(%S+)%s+(%S+)") do
      vertices[#vertices + 1] = { tonumber(x), tonumber(y), tonumber(z) }
    end
    local x, y, z = data:match("^v%s+(%S+)%s+(%S+)%s+(%S+)")
    if x then vertices[#vertices + 1] = { tonumber(x), tonumber(y), tonumber(z) } end
  else
    error("at = \"auto\" reads only STL and OBJ meshes; give at = \"x,y,z\" (m) for '" .. name .. "'")
  end
  if #vertices == 0 then
    error("mesh '" .. name .. "': no vertices found for at = \"auto\"; give at = \"x,y,z\"")
  end
  return vertices
end
-- sim:tool's rotation: about x, then y, then z (fixed axes), after the scale.
local function place(v)
  local cx, sx = math.cos(rotate[1]), math.sin(rotate[1])
  local cy, sy = math.cos(rotate[2]), math.sin(rotate[2])
  local cz, sz = math.cos(rotate[3]), math.sin(rotate[3])
  local x, y, z = v[1] * p.scale, v[2] * p.scale, v[3] * p.scale
  y, z = cx * y - sx * z, sx * y + cx * z
  x, z = cy * x + sy * z, -sy * x + cy * z
  x, y = cz * x - sz * y, sz * x + cz * y
  return { x, y, z }
end

-- The block and where the tool meets it.
local half, height = level.side / 2, level.height
local centre = { 0, 0, height / 2 }
local first_face, last_face = math.huge, -math.huge   -- the block's extent along d
for _, cx in ipairs { -half, half } do
  for _, cy in ipairs { -half, half } do
    for _, cz in ipairs { 0, height } do
      local h = dot({ cx, cy, cz }, d)
      first_face, last_face = math.min(first_face, h), math.max(last_face, h)
    end
  end
end
local gap = 0.2e-3
local at
if p.at == "auto" then
  local lo, hi = { math.huge, math.huge, math.huge }, { -math.huge, -math.huge, -math.huge }
  local placed = {}
  for _, v in ipairs(mesh_vertices(p.mesh)) do
    local w = place(v)
    placed[#placed + 1] = w
    for k = 1, 3 do lo[k], hi[k] = math.min(lo[k], w[k]), math.max(hi[k], w[k]) end
  end
  local middle = { (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2, (lo[3] + hi[3]) / 2 }
  local base = { centre[1] - middle[1], centre[2] - middle[2], centre[3] - middle[3] }
  local front = -math.huge
  for _, w in ipairs(placed) do
    front = math.max(front, dot({ base[1] + w[1], base[2] + w[2], base[3] + w[3] }, d))
  end
  local t = first_face - gap - front
  at = { base[1] + t * d[1], base[2] + t * d[2], base[3] + t * d[3] }
else
  at = three_numbers(p.at, "at (or \"auto\")")
end
local travel = p.travel > 0 and p.travel or gap + p.push * (last_face - first_face)
local duration = travel / p.velocity

-- The paper's Table 1 (ice) and Table 2 (bonds).
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3,
                            restitution = 0.2, rolling_friction = 0.2 }
local sim = firn.simulation { timestep_fraction = 0.5, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin",
                              contact_options = { rolling = "epsd" }, expected_speed = 2 * p.velocity }
local snow = sim:pack { region = firn.box { min = { -half, -half, 0 }, max = { half, half, height } },
                        diameter = 1e-3, density = p.density, material = ice, seed = p.seed }
-- The paper's bonds (Table 1: Eb = 90 GPa, 2 MPa strengths: sim:bond's defaults).
sim:bond { particles = snow, distance = 1.1, ratio = p.ratio }
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice, name = "floor" }
if math.abs(d[3]) < math.max(math.abs(d[1]), math.abs(d[2])) then
  local k = math.abs(d[1]) >= math.abs(d[2]) and 1 or 2
  local sign = d[k] > 0 and 1 or -1
  local point, normal = { 0, 0, 0 }, { 0, 0, 0 }
  point[k], normal[k] = sign * half, -sign
  sim:plane { point = point, normal = normal, material = ice, name = "backstop" }
end

local tool = sim:tool { mesh = p.mesh, scale = p.scale, rotate = rotate, at = at, material = ice, name = "tool",
                        velocity = { p.velocity * d[1], p.velocity * d[2], p.velocity * d[3] } }

local function displacement()
  local x = tool:position()
  return dot({ x[1] - at[1], x[2] - at[2], x[3] - at[3] }, d)
end
-- The force columns are interval means from tool:mean_force, whose only caller is this record
-- (it restarts the mean at every call); the rows after the gap is closed give the printed results.
local mean = { 0, 0, 0 }
local peak, sum, rows = -math.huge, 0, 0
local contact_time = gap / p.velocity
local function push_force()
  local f = tool:mean_force()
  mean = f
  local along = -dot(f, d)      -- the tool's force on the snow, along the direction
  if sim:time() > contact_time + 1e-12 then
    peak, sum, rows = math.max(peak, along), sum + along, rows + 1
  end
  return along
end
sim:output { every = p.every > 0 and p.every or duration / 20 }
sim:record { every = duration / 300,
             columns = { "time", { "displacement", displacement, "m" }, { "force_N", push_force },
                         { "fx", function() return mean[1] end, "N" }, { "fy", function() return mean[2] end, "N" },
                         { "fz", function() return mean[3] end, "N" }, "bonds_intact", "bonds_broken" } }
sim:run { time = duration }

if rows == 0 and sim:step_count() > 0 then error("no record row after the tool reached the block") end
-- The block's section across the direction: what a plate covering it presses on.
local section = level.side * level.side * math.abs(d[3]) + level.side * height * (math.abs(d[1]) + math.abs(d[2]))
firn.result("peak_force", rows > 0 and peak or 0, "N",
            string.format("> 0 pushes; a tool covering the block's %.3g m2 section: about %.3g - %.3g N " ..
                          "(the model snow's strength of about 1 - 12 kPa, docs/validation.md)",
                          section, 1e3 * section, 1.2e4 * section))
firn.result("mean_force", sum / math.max(rows, 1), "N", "mean along the direction after the 0.2 mm gap is closed")
firn.result("final_displacement", displacement(), "m", string.format("%.4g", travel))
firn.result("density", snow.density, "kg/m3", tostring(p.density))
