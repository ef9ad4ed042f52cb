#pragma once
// Rigid triangle meshes for tools: loading (through assimp), the topology that
// tells which triangles share an edge or a vertex, a grid over the triangles,
// and the closest point of a triangle to a sphere centre.
#include <firn/types.hpp>

#include <array>
#include <span>
#include <string>
#include <vector>

namespace firn {

/// Where on a triangle the closest point to a query point lies.
enum class TriangleFeature : std::uint8_t { face, edge, vertex };

struct ClosestPoint {
  Vec3 point;              ///< on the triangle
  double distance2;        ///< squared distance from the query point, m^2
  TriangleFeature feature;
  int local;               ///< edge k (corners k and k+1) or corner k; 0 for the face
};

/// Closest point on triangle (a, b, c) to p, after Ericson, Real-Time Collision
/// Detection (2005), 5.1.5. A point within a relative 1e-9 of an edge or a corner
/// is classified as on it, so that neighbouring triangles agree on the feature.
ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

/// What loading and cleaning a mesh did, for the caller's messages.
struct MeshReport {
  std::size_t triangles_read = 0;
  std::size_t degenerate_dropped = 0;  ///< zero-area triangles removed
  std::size_t vertices_read = 0;
  std::size_t vertices_merged = 0;     ///< duplicates joined into one vertex
};

class TriangleMesh;

/// One contact of a sphere with a mesh, in the mesh's frame.
struct MeshContact {
  Index triangle;        ///< the triangle that found it (per-triangle forces go to it)
  std::int64_t feature;  ///< face t, edge (triangles + e) or vertex (triangles + edges + v)
  Vec3 point;            ///< closest point on the mesh
  Vec3 normal;           ///< unit, from the mesh toward the sphere centre
  double overlap;        ///< radius - distance, > 0
};

/// The contacts of a sphere (centre, radius) with the `candidates` triangles of
/// `mesh`, one per touched feature: a contact on an edge or a vertex counts only
/// when no triangle sharing that edge or vertex is closer, and contacts at the same
/// point count once. So a sphere on a flat or convex surface meets one contact
/// whatever the triangulation; in a concave corner it meets each face.
/// `candidate_bounds`, when given, holds each candidate's bounding_sphere() in the same
/// order (a copy next to the list, so that the first rejection streams through memory).
void sphere_mesh_contacts(const TriangleMesh& mesh, const Vec3& centre, double radius,
                          std::span<const Index> candidates, std::vector<MeshContact>& out,
                          const Eigen::Vector4d* candidate_bounds = nullptr);

class TriangleMesh {
 public:
  using Triangle = std::array<Index, 3>;

  TriangleMesh() = default;
  /// Joins vertices at the same position, drops zero-area triangles and builds the
  /// topology. Throws firn::Error naming `what` for non-finite coordinates, an
  /// index out of range, or no triangle left.
  TriangleMesh(std::vector<Vec3> vertices, const std::vector<Triangle>& triangles, const std::string& what = "mesh",
               MeshReport* report = nullptr);

  /// Reads any format assimp reads (STL, OBJ, PLY, ...), every mesh of the file in
  /// its node's placement, coordinates multiplied by `scale`. Errors name the file.
  static TriangleMesh load(const std::string& path, double scale = 1.0, MeshReport* report = nullptr);

  const std::vector<Vec3>& vertices() const { return vertices_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  std::size_t triangle_count() const { return triangles_.size(); }
  std::size_t edge_count() const { return edge_start_.empty() ? 0 : edge_start_.size() - 1; }
  /// Edge ids of triangle t: edge k joins corners k and (k + 1) % 3.
  const Triangle& triangle_edges(std::size_t t) const { return triangle_edges_[t]; }
  std::span<const Index> edge_triangles(Index edge) const;
  std::span<const Index> vertex_triangles(Index vertex) const;
  /// Corner k of triangle t (stored per triangle: the contact loop reads them without indirection).
  const Vec3& corner(std::size_t t, int k) const { return corners_[t][static_cast<std::size_t>(k)]; }
  /// A sphere around triangle t (centre, radius) for a cheap rejection before the closest point.
  const Eigen::Vector4d& bounding_sphere(std::size_t t) const { return bounds_[t]; }
  /// Plane of triangle t: unit normal n (by the winding) and offset n . x.
  const Eigen::Vector4d& plane(std::size_t t) const { return planes_[t]; }
  Vec3 normal(std::size_t t) const;  ///< unit, by the corners' winding
  double area(std::size_t t) const;
  /// Area seen along `axis` (unit): half the sum of |n . axis| A, the footprint of a closed body.
  double projected_area(const Vec3& axis) const;
  Vec3 lower() const { return lower_; }  ///< bounding box
  Vec3 upper() const { return upper_; }

  /// Moves every vertex: x -> rotation x + offset (rigid; the topology stays).
  void transform(const Eigen::Matrix3d& rotation, const Vec3& offset);

  /// Builds the grid over the triangles that triangles_near() searches; `cell` (m)
  /// is raised where needed to keep the grid's size near the triangle count.
  void build_index(double cell);
  bool has_index() const { return !cell_start_.empty(); }
  /// Appends to `out` the triangles closer than `reach` to p, each once, ascending.
  void triangles_near(const Vec3& p, double reach, std::vector<Index>& out) const;

 private:
  void build_topology();
  void build_triangle_data();  ///< corners_ and bounds_ from vertices_

  std::vector<Vec3> vertices_;
  std::vector<Triangle> triangles_;
  std::vector<Triangle> triangle_edges_;
  std::vector<std::array<Vec3, 3>> corners_;
  std::vector<Eigen::Vector4d> bounds_, planes_;
  std::vector<Index> edge_start_, edge_triangles_;      // CSR: edge -> triangles
  std::vector<Index> vertex_start_, vertex_triangles_;  // CSR: vertex -> triangles
  Vec3 lower_ = Vec3::Zero(), upper_ = Vec3::Zero();
  // Grid: cells of size cell_ from grid_lower_, dims_ per axis, CSR cell -> triangles.
  double cell_ = 0.0;
  Vec3 grid_lower_ = Vec3::Zero();
  std::array<std::int64_t, 3> dims_{0, 0, 0};
  std::vector<std::int64_t> cell_start_;
  std::vector<Index> cell_triangles_;
};

}  // namespace firn
