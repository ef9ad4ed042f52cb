// Triangle meshes: the closest point on a triangle, sphere-mesh contacts, the mesh's topology
// (edges, vertices), its grid of triangles; reading a file is io/mesh_reader.cpp.
#include <firn/mesh.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace firn {

namespace {

/// Points this close (relative) to an edge or a corner count as on it.
constexpr double snap = 1e-9;

ClosestPoint on_segment(const Vec3& p, const Vec3& from, const Vec3& to, int edge) {
  const Vec3 d = to - from;
  const double len2 = d.squaredNorm();
  double t = len2 > 0 ? (p - from).dot(d) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  ClosestPoint cp;
  if (t <= snap) {
    cp.point = from;
    cp.feature = TriangleFeature::vertex;
    cp.local = edge;
  } else if (t >= 1.0 - snap) {
    cp.point = to;
    cp.feature = TriangleFeature::vertex;
    cp.local = (edge + 1) % 3;
  } else {
    cp.point = from + t * d;
    cp.feature = TriangleFeature::edge;
    cp.local = edge;
  }
  cp.distance2 = (p - cp.point).squaredNorm();
  return cp;
}

ClosestPoint at_corner(const Vec3& p, const Vec3& corner, int k) {
  return ClosestPoint{corner, (p - corner).squaredNorm(), TriangleFeature::vertex, k};
}

}  // namespace

ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Voronoi regions of the corners and edges in turn, then the face.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return at_corner(p, a, 0);
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return at_corner(p, b, 1);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return on_segment(p, a, b, 0);
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return at_corner(p, c, 2);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return on_segment(p, c, a, 2);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return on_segment(p, b, c, 1);
  const double sum = va + vb + vc;
  if (!(sum > 0)) return on_segment(p, a, b, 0);  // degenerate triangle: its edges are all there is
  const double u = va / sum, v = vb / sum, w = vc / sum;
  // Barely inside: on the edge opposite the smallest weight, so both triangles sharing it agree.
  if (u <= snap) return on_segment(p, b, c, 1);
  if (v <= snap) return on_segment(p, c, a, 2);
  if (w <= snap) return on_segment(p, a, b, 0);
  ClosestPoint r;
  r.point = u * a + v * b + w * c;
  r.distance2 = (p - r.point).squaredNorm();
  r.feature = TriangleFeature::face;
  r.local = 0;
  return r;
}

// ------------------------------------------------------------------ contacts

void sphere_mesh_contacts(const TriangleMesh& mesh, const Vec3& centre, double radius,
                          std::span<const Index> candidates, std::vector<MeshContact>& out,
                          const Eigen::Vector4d* candidate_bounds) {
  struct Touch {
    Index triangle;
    std::int64_t feature;
    ClosestPoint cp;
  };
  // Small per-call buffers: one sphere meets a handful of triangles.
  thread_local std::vector<Touch> touches;
  thread_local std::vector<Index> near, coplanar;
  thread_local std::vector<std::pair<Vec3, Vec3>> faces;  // (normal, contact point) of each face contact
  touches.clear();
  near.clear();
  coplanar.clear();
  faces.clear();
  const double r2 = radius * radius;
  const auto ntri = static_cast<std::int64_t>(mesh.triangle_count());
  const auto nedge = static_cast<std::int64_t>(mesh.edge_count());
  // Cheap rejections first: the triangle's bounding sphere, then its plane.
  std::size_t nearest = 0;
  double nearest_distance2 = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const Index t = candidates[k];
    const auto ts = static_cast<std::size_t>(t);
    const Eigen::Vector4d& b = candidate_bounds ? candidate_bounds[k] : mesh.bounding_sphere(ts);
    const double reach = radius + b[3];
    const double to_centroid2 = (centre - b.head<3>()).squaredNorm();
    if (to_centroid2 >= reach * reach) continue;
    const Eigen::Vector4d& plane = mesh.plane(ts);
    if (std::abs(plane.head<3>().dot(centre) - plane[3]) >= radius) continue;
    if (to_centroid2 < nearest_distance2) nearest_distance2 = to_centroid2, nearest = near.size();
    near.push_back(t);
  }
  if (near.empty()) return;
  // The triangle nearest the centre usually holds its foot point: with that face
  // contact found first, the triangles in the same plane are skipped (on a mesh finer
  // than the sphere, dozens whose edges and corners the rule below would drop anyway).
  std::swap(near[0], near[nearest]);
  auto in_found_face_plane = [&](std::size_t ts) {
    const Eigen::Vector4d& plane = mesh.plane(ts);
    for (const auto& [normal, point] : faces)
      if (std::abs(plane.head<3>().dot(normal)) > 1.0 - 5e-9 &&
          std::abs(plane.head<3>().dot(point) - plane[3]) < 1e-3 * radius)
        return true;
    return false;
  };
  for (Index t : near) {
    const auto ts = static_cast<std::size_t>(t);
    if (!faces.empty() && in_found_face_plane(ts)) {
      coplanar.push_back(t);
      continue;
    }
    const ClosestPoint cp = closest_point_on_triangle(centre, mesh.corner(ts, 0), mesh.corner(ts, 1), mesh.corner(ts, 2));
    if (cp.distance2 >= r2) continue;
    std::int64_t feature = t;
    if (cp.feature == TriangleFeature::edge) feature = ntri + mesh.triangle_edges(ts)[cp.local];
    if (cp.feature == TriangleFeature::vertex) feature = ntri + nedge + mesh.triangles()[ts][cp.local];
    if (cp.feature == TriangleFeature::face) faces.emplace_back(mesh.plane(ts).head<3>(), cp.point);
    touches.push_back(Touch{t, feature, cp});
  }
  if (touches.empty()) return;
  auto distance2_of = [&](Index t) {
    for (const Touch& q : touches)
      if (q.triangle == t) return q.cp.distance2;
    // A triangle skipped in a face's plane: its distance, now that it matters.
    if (std::find(coplanar.begin(), coplanar.end(), t) != coplanar.end()) {
      const auto ts = static_cast<std::size_t>(t);
      return closest_point_on_triangle(centre, mesh.corner(ts, 0), mesh.corner(ts, 1), mesh.corner(ts, 2)).distance2;
    }
    return r2;  // not touching: farther than the radius
  };
  // An edge or vertex contact is the surface's only when no triangle that shares
  // the edge or vertex comes closer (on a flat or convex patch, that triangle's
  // own contact is the one to keep).
  thread_local std::vector<const Touch*> kept;
  kept.clear();
  for (const Touch& q : touches) {
    bool valid = true;
    if (q.cp.feature != TriangleFeature::face) {
      const auto shared = q.cp.feature == TriangleFeature::edge
                              ? mesh.edge_triangles(static_cast<Index>(q.feature - ntri))
                              : mesh.vertex_triangles(static_cast<Index>(q.feature - ntri - nedge));
      const double tolerance = 1e-12 * r2;
      for (Index s : shared)
        if (s != q.triangle && distance2_of(s) < q.cp.distance2 - tolerance) {
          valid = false;
          break;
        }
    }
    if (valid) kept.push_back(&q);
  }
  // Deepest first; a feature, or a point, met twice counts once.
  std::sort(kept.begin(), kept.end(), [](const Touch* x, const Touch* y) {
    return x->cp.distance2 != y->cp.distance2 ? x->cp.distance2 < y->cp.distance2 : x->feature < y->feature;
  });
  const std::size_t first_out = out.size();
  const double same_point2 = 1e-12 * r2;
  for (const Touch* q : kept) {
    bool duplicate = false;
    for (std::size_t k = first_out; k < out.size() && !duplicate; ++k)
      duplicate = out[k].feature == q->feature || (out[k].point - q->cp.point).squaredNorm() < same_point2;
    if (duplicate) continue;
    const double distance = std::sqrt(q->cp.distance2);
    Vec3 normal;
    if (distance > 1e-12 * radius) {
      normal = (centre - q->cp.point) / distance;
    } else {
      normal = mesh.normal(static_cast<std::size_t>(q->triangle));  // centre on the surface: either side will do
    }
    out.push_back(MeshContact{q->triangle, q->feature, q->cp.point, normal, radius - distance});
  }
}

// ------------------------------------------------------------------ TriangleMesh

namespace {

struct PositionHash {
  std::size_t operator()(const Vec3& v) const {
    std::size_t h = 0;
    for (int k = 0; k < 3; ++k) h = h * 1000003u ^ std::hash<double>{}(v[k]);
    return h;
  }
};
struct PositionEqual {
  bool operator()(const Vec3& a, const Vec3& b) const { return a.x() == b.x() && a.y() == b.y() && a.z() == b.z(); }
};

}  // namespace

TriangleMesh::TriangleMesh(std::vector<Vec3> vertices, const std::vector<Triangle>& triangles, const std::string& what,
                           MeshReport* report) {
  MeshReport local;
  MeshReport& rep = report ? *report : local;
  rep.vertices_read = vertices.size();
  rep.triangles_read = triangles.size();
  for (std::size_t v = 0; v < vertices.size(); ++v)
    if (!vertices[v].allFinite()) {
      std::ostringstream o;
      o << what << ": vertex " << v << " has a coordinate that is not a finite number (" << vertices[v].x() << ", "
        << vertices[v].y() << ", " << vertices[v].z() << ")";
      throw Error(o.str());
    }
  // Join vertices at the same position (STL repeats them per triangle).
  std::unordered_map<Vec3, Index, PositionHash, PositionEqual> seen;
  std::vector<Index> joined(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const Vec3 x = vertices[v] + Vec3::Zero();  // -0 + 0 is +0: the same place
    auto [it, added] = seen.emplace(x, static_cast<Index>(vertices_.size()));
    if (added) vertices_.push_back(x);
    joined[v] = it->second;
  }
  rep.vertices_merged = vertices.size() - vertices_.size();
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    Triangle tri;
    for (int k = 0; k < 3; ++k) {
      const Index v = triangles[t][k];
      if (v < 0 || static_cast<std::size_t>(v) >= vertices.size())
        throw Error(what + ": triangle " + std::to_string(t) + " refers to vertex " + std::to_string(v) + " of " +
                    std::to_string(vertices.size()));
      tri[k] = joined[static_cast<std::size_t>(v)];
    }
    const Vec3 &a = vertices_[tri[0]], &b = vertices_[tri[1]], &c = vertices_[tri[2]];
    const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const bool degenerate = tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] ||
                            !((b - a).cross(c - a).norm() > 1e-12 * longest2);
    if (degenerate) {
      ++rep.degenerate_dropped;
      continue;
    }
    triangles_.push_back(tri);
  }
  if (triangles_.empty())
    throw Error(what + ": no triangles" +
                (rep.degenerate_dropped ? " (all " + std::to_string(rep.degenerate_dropped) + " have zero area)" : ""));
  // Vertices no triangle uses are dropped too (points of an OBJ, degenerate leftovers).
  std::vector<Index> used(vertices_.size(), -1);
  std::vector<Vec3> kept;
  for (auto& tri : triangles_)
    for (auto& v : tri) {
      if (used[v] < 0) {
        used[v] = static_cast<Index>(kept.size());
        kept.push_back(vertices_[v]);
      }
      v = used[v];
    }
  vertices_.swap(kept);
  build_topology();
}

void TriangleMesh::build_topology() {
  const std::size_t nv = vertices_.size(), nt = triangles_.size();
  std::unordered_map<std::uint64_t, Index> edge_id;
  triangle_edges_.resize(nt);
  std::vector<std::pair<Index, Index>> edge_of_triangle;  // (edge, triangle)
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      auto a = static_cast<std::uint64_t>(triangles_[t][k]), b = static_cast<std::uint64_t>(triangles_[t][(k + 1) % 3]);
      if (a > b) std::swap(a, b);
      auto [it, added] = edge_id.emplace(a << 32 | b, static_cast<Index>(edge_id.size()));
      triangle_edges_[t][k] = it->second;
      edge_of_triangle.emplace_back(it->second, static_cast<Index>(t));
    }
  auto to_csr = [](std::size_t count, std::vector<std::pair<Index, Index>>& items, std::vector<Index>& start,
                   std::vector<Index>& list) {
    std::sort(items.begin(), items.end());
    start.assign(count + 1, 0);
    for (const auto& [key, t] : items) ++start[static_cast<std::size_t>(key) + 1];
    for (std::size_t k = 0; k < count; ++k) start[k + 1] += start[k];
    list.resize(items.size());
    for (std::size_t k = 0; k < items.size(); ++k) list[k] = items[k].second;
  };
  to_csr(edge_id.size(), edge_of_triangle, edge_start_, edge_triangles_);
  std::vector<std::pair<Index, Index>> vertex_of_triangle;
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) vertex_of_triangle.emplace_back(triangles_[t][k], static_cast<Index>(t));
  to_csr(nv, vertex_of_triangle, vertex_start_, vertex_triangles_);
  build_triangle_data();
}

void TriangleMesh::build_triangle_data() {
  corners_.resize(triangles_.size());
  bounds_.resize(triangles_.size());
  planes_.resize(triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    for (int k = 0; k < 3; ++k) corners_[t][static_cast<std::size_t>(k)] = vertices_[static_cast<std::size_t>(triangles_[t][k])];
    // The centroid and the farthest corner from it: not the smallest sphere, but close and cheap.
    const Vec3 centroid = (corners_[t][0] + corners_[t][1] + corners_[t][2]) / 3.0;
    double r2 = 0.0;
    for (const Vec3& c : corners_[t]) r2 = std::max(r2, (c - centroid).squaredNorm());
    bounds_[t] << centroid, std::sqrt(r2) * (1.0 + 1e-12);
    const Vec3 n = (corners_[t][1] - corners_[t][0]).cross(corners_[t][2] - corners_[t][0]).normalized();
    planes_[t] << n, n.dot(corners_[t][0]);
  }
  lower_ = upper_ = vertices_.front();
  for (const Vec3& v : vertices_) {
    lower_ = lower_.cwiseMin(v);
    upper_ = upper_.cwiseMax(v);
  }
}

std::span<const Index> TriangleMesh::edge_triangles(Index e) const {
  const auto k = static_cast<std::size_t>(e);
  return {edge_triangles_.data() + edge_start_[k], static_cast<std::size_t>(edge_start_[k + 1] - edge_start_[k])};
}

std::span<const Index> TriangleMesh::vertex_triangles(Index v) const {
  const auto k = static_cast<std::size_t>(v);
  return {vertex_triangles_.data() + vertex_start_[k], static_cast<std::size_t>(vertex_start_[k + 1] - vertex_start_[k])};
}

Vec3 TriangleMesh::normal(std::size_t t) const {
  return (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0)).normalized();
}

double TriangleMesh::area(std::size_t t) const {
  return 0.5 * (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0)).norm();
}

double TriangleMesh::projected_area(const Vec3& axis) const {
  double sum = 0.0;
  for (std::size_t t = 0; t < triangles_.size(); ++t) sum += std::abs(normal(t).dot(axis)) * area(t);
  return 0.5 * sum;
}

void TriangleMesh::transform(const Eigen::Matrix3d& rotation, const Vec3& offset) {
  for (Vec3& v : vertices_) v = rotation * v + offset;
  build_triangle_data();
  cell_start_.clear();  // the grid no longer fits
}

void TriangleMesh::build_index(double cell) {
  const std::size_t nt = triangles_.size();
  const Vec3 extent = upper_ - lower_;
  if (!(cell > 0)) cell = std::max(extent.maxCoeff(), 1e-12);
  // Keep the grid near the triangle count: finer cells would mostly be empty.
  const double limit = 4.0 * static_cast<double>(nt) + 64.0;
  auto dims_for = [&](double c) {
    std::array<std::int64_t, 3> d;
    for (int k = 0; k < 3; ++k) d[k] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(extent[k] / c)));
    return d;
  };
  auto count = [](const std::array<std::int64_t, 3>& d) { return static_cast<double>(d[0]) * d[1] * d[2]; };
  while (count(dims_for(cell)) > limit) cell *= 1.25;
  cell_ = cell;
  dims_ = dims_for(cell);
  grid_lower_ = lower_;
  auto clamp_cell = [&](double x, int k) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x - grid_lower_[k]) / cell_)), 0, dims_[k] - 1);
  };
  std::vector<std::pair<std::int64_t, Index>> entries;
  entries.reserve(nt * 2);
  for (std::size_t t = 0; t < nt; ++t) {
    Vec3 lo = corner(t, 0), hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(corner(t, k));
      hi = hi.cwiseMax(corner(t, k));
    }
    std::array<std::int64_t, 3> a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = clamp_cell(lo[k], k);
      b[k] = clamp_cell(hi[k], k);
    }
    for (std::int64_t z = a[2]; z <= b[2]; ++z)
      for (std::int64_t y = a[1]; y <= b[1]; ++y)
        for (std::int64_t x = a[0]; x <= b[0]; ++x)
          entries.emplace_back((z * dims_[1] + y) * dims_[0] + x, static_cast<Index>(t));
  }
  std::sort(entries.begin(), entries.end());
  const auto ncell = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
  cell_start_.assign(ncell + 1, 0);
  for (const auto& e : entries) ++cell_start_[static_cast<std::size_t>(e.first) + 1];
  for (std::size_t k = 0; k < ncell; ++k) cell_start_[k + 1] += cell_start_[k];
  cell_triangles_.resize(entries.size());
  for (std::size_t k = 0; k < entries.size(); ++k) cell_triangles_[k] = entries[k].second;
}

void TriangleMesh::triangles_near(const Vec3& p, double reach, std::vector<Index>& out) const {
  if (cell_start_.empty()) throw Error("TriangleMesh::triangles_near before build_index");
  const std::size_t first = out.size();
  std::array<std::int64_t, 3> a, b;
  for (int k = 0; k < 3; ++k) {
    if (p[k] + reach < lower_[k] || p[k] - reach > upper_[k]) return;  // the box is out of reach
    const double lo = (p[k] - reach - grid_lower_[k]) / cell_, hi = (p[k] + reach - grid_lower_[k]) / cell_;
    a[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(lo)), 0, dims_[k] - 1);
    b[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(hi)), 0, dims_[k] - 1);
  }
  for (std::int64_t z = a[2]; z <= b[2]; ++z)
    for (std::int64_t y = a[1]; y <= b[1]; ++y)
      for (std::int64_t x = a[0]; x <= b[0]; ++x) {
        const auto c = static_cast<std::size_t>((z * dims_[1] + y) * dims_[0] + x);
        for (std::int64_t q = cell_start_[c]; q < cell_start_[c + 1]; ++q) out.push_back(cell_triangles_[q]);
      }
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
  out.erase(std::unique(out.begin() + static_cast<std::ptrdiff_t>(first), out.end()), out.end());
  const double reach2 = reach * reach;
  auto far = [&](Index t) {
    const auto ts = static_cast<std::size_t>(t);
    return closest_point_on_triangle(p, corner(ts, 0), corner(ts, 1), corner(ts, 2)).distance2 >= reach2;
  };
  out.erase(std::remove_if(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(), far), out.end());
}

}  // namespace firn

