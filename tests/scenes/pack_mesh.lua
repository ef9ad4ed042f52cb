-- sim:pack into a closed mesh (firn.mesh_region); case = "open" tries an open mesh.
local p = firn.params { case = "ok", density = 350.0 }
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
local mesh = p.case == "open" and "../data/meshes/plate.stl" or "../data/meshes/box.stl"
local region = firn.mesh_region { mesh = mesh, at = {0, 0, 0.01} }
firn.result("region_volume", region.volume, "m3")
firn.result("region_triangles", region.triangles, "-")
local snow = sim:pack { region = region, diameter = 1e-3, density = p.density, material = ice, seed = 2 }
firn.result("count", snow.count, "-")
local lowest, highest = 1, -1
for n = 1, sim:particle_count() do
  local z = sim:particle(n).position[3]
  lowest, highest = math.min(lowest, z), math.max(highest, z)
end
firn.result("lowest", lowest, "m")
firn.result("highest", highest, "m")
