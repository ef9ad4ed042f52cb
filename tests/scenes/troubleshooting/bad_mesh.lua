-- docs/troubleshooting.md: a mesh file assimp cannot read, here a PLY with a 'comment' line among its faces.
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:tool { name = "scan", mesh = "tests/data/meshes/comment_in_faces.ply", material = ice }
