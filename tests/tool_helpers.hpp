#pragma once
// Meshes made in code for the tool tests: a subdivided square plate and a box.
#include <firn/tool.hpp>

#include <vector>

namespace firn_test {

/// Square [-half, half]^2 at z = 0, n x n squares each split in two (2 n^2 triangles), normal +z.
inline firn::TriangleMesh plate_mesh(double half, int n) {
  std::vector<firn::Vec3> v;
  std::vector<firn::TriangleMesh::Triangle> t;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.emplace_back(-half + 2 * half * i / n, -half + 2 * half * j / n, 0.0);
  auto at = [n](int i, int j) { return static_cast<firn::Index>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      t.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return firn::TriangleMesh(std::move(v), t, "plate");
}

/// Closed box [lo, hi], 12 triangles, outward normals.
inline firn::TriangleMesh box_mesh(const firn::Vec3& lo, const firn::Vec3& hi) {
  std::vector<firn::Vec3> v;
  for (int k = 0; k < 8; ++k) v.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const std::vector<firn::TriangleMesh::Triangle> t = {
      {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6},  // z- , z+
      {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},  // y-, y+
      {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}}; // x-, x+
  return firn::TriangleMesh(std::move(v), t, "box");
}

inline firn::Tool make_tool(const std::string& name, firn::TriangleMesh mesh, firn::Index material,
                            const firn::Vec3& position = firn::Vec3::Zero()) {
  firn::Tool tool;
  tool.name = name;
  tool.mesh = std::move(mesh);
  tool.material = material;
  tool.position = position;
  return tool;
}

/// A motion of one stage at constant velocity.
inline std::vector<firn::ToolMotion> constant_motion(const firn::Vec3& velocity,
                                                     const firn::Vec3& angular_velocity = firn::Vec3::Zero()) {
  firn::ToolMotion m;
  m.velocity = velocity;
  m.angular_velocity = angular_velocity;
  return {m};
}

}  // namespace firn_test
