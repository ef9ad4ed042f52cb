// Triangle meshes (firn/mesh.hpp): the closest point of a triangle against an
// independent reference and a dense sampling, construction and topology, loading
// through assimp, rigid transforms, the spatial index against brute force, and the
// sphere-mesh contacts: one contact on a flat or convex surface whatever the
// triangulation (edges, vertices, fans, fine plates), one per face in a concave corner.
#include <firn/mesh.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#ifndef FIRN_SOURCE_DIR
#error "FIRN_SOURCE_DIR must name the source directory (for tests/data/meshes)"
#endif

using firn::ClosestPoint;
using firn::Index;
using firn::MeshContact;
using firn::MeshReport;
using firn::TriangleFeature;
using firn::TriangleMesh;
using firn::Vec3;
using Catch::Matchers::WithinAbs;

namespace {

using Tri = TriangleMesh::Triangle;

std::string mesh_file(const std::string& name) { return std::string(FIRN_SOURCE_DIR) + "/tests/data/meshes/" + name; }

/// Loads a test mesh, failing clearly when the data file is missing.
TriangleMesh load_data(const std::string& name, double scale = 1.0, MeshReport* report = nullptr) {
  const std::string path = mesh_file(name);
  INFO("test data file " << path);
  REQUIRE(std::filesystem::exists(path));
  return TriangleMesh::load(path, scale, report);
}

/// What f threw: whether it was a firn::Error, and the message ("no throw" when nothing).
struct Thrown {
  bool firn_error = false;
  std::string message = "no throw";
};

Thrown thrown_by(const std::function<void()>& f) {
  try {
    f();
  } catch (const firn::Error& e) {
    return {true, e.what()};
  } catch (const std::exception& e) {
    return {false, std::string("other exception: ") + e.what()};
  } catch (...) {
    return {false, "other exception"};
  }
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---- independent reference geometry ---------------------------------------------------

double segment_distance2(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double dd = d.squaredNorm();
  const double t = dd > 0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).squaredNorm();
}

/// Exact squared distance from p to triangle (a, b, c): the plane distance where the
/// projection falls inside, else the nearest of the three sides.
double reference_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  double best = std::min({segment_distance2(p, a, b), segment_distance2(p, b, c), segment_distance2(p, c, a)});
  const Vec3 n = (b - a).cross(c - a);
  const double nn = n.squaredNorm();
  if (nn > 0) {
    const Vec3 q = p - ((p - a).dot(n) / nn) * n;
    const double s0 = (b - a).cross(q - a).dot(n), s1 = (c - b).cross(q - b).dot(n), s2 = (a - c).cross(q - c).dot(n);
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) best = std::min(best, (p - q).squaredNorm());
  }
  return best;
}

double reference_distance2(const TriangleMesh& m, std::size_t t, const Vec3& p) {
  return reference_distance2(p, m.corner(t, 0), m.corner(t, 1), m.corner(t, 2));
}

/// Minimum squared distance over a barycentric sampling with n steps per side.
double sampled_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int n) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const Vec3 q = a + (double(i) / n) * (b - a) + (double(j) / n) * (c - a);
      best = std::min(best, (p - q).squaredNorm());
    }
  return best;
}

const char* feature_name(TriangleFeature f) {
  switch (f) {
    case TriangleFeature::face: return "face";
    case TriangleFeature::edge: return "edge";
    case TriangleFeature::vertex: return "vertex";
  }
  return "?";
}

std::string describe(const ClosestPoint& cp) {
  std::ostringstream s;
  s.precision(17);
  s << feature_name(cp.feature) << " " << cp.local << " point (" << cp.point.transpose() << ") d2 " << cp.distance2;
  return s.str();
}

// ---- meshes built in code -------------------------------------------------------------

/// A flat square plate of side `size` at z = 0 centred on the origin, n x n squares each
/// split in two (winding +z). jitter (fraction of a square) moves the interior vertices
/// in the plane; random_diagonals picks each square's diagonal at random.
TriangleMesh grid_plate(double size, int n, double jitter = 0.0, bool random_diagonals = false, unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = size / n;
  std::vector<Vec3> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      Vec3 x(-size / 2 + i * h, -size / 2 + j * h, 0.0);
      if (jitter > 0 && i > 0 && j > 0 && i < n && j < n) x += Vec3(jitter * h * u(rng), jitter * h * u(rng), 0.0);
      v.push_back(x);
    }
  auto id = [n](int i, int j) { return static_cast<Index>(j * (n + 1) + i); };
  std::vector<Tri> t;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Index a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (random_diagonals && u(rng) < 0) {
        t.push_back({a, b, d});
        t.push_back({b, c, d});
      } else {
        t.push_back({a, b, c});
        t.push_back({a, c, d});
      }
    }
  return TriangleMesh(std::move(v), t, "grid plate");
}

/// The cube [-h, h]^3 with outward winding, 12 triangles.
TriangleMesh cube(double h) {
  std::vector<Vec3> v;
  for (int k = 0; k < 8; ++k) v.emplace_back(k & 1 ? h : -h, k & 2 ? h : -h, k & 4 ? h : -h);
  // Faces as quads (counter-clockwise seen from outside), split along their first diagonal.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::vector<Tri> t;
  for (const auto& q : quads) {
    t.push_back({q[0], q[1], q[2]});
    t.push_back({q[0], q[2], q[3]});
  }
  return TriangleMesh(std::move(v), t, "cube");
}

std::vector<Index> all_triangles(const TriangleMesh& m) {
  std::vector<Index> c(m.triangle_count());
  std::iota(c.begin(), c.end(), Index{0});
  return c;
}

// ---- contact checks -------------------------------------------------------------------

std::string describe(const std::vector<MeshContact>& out) {
  std::ostringstream s;
  s.precision(17);
  s << out.size() << " contact(s)";
  for (const auto& c : out)
    s << "\n  triangle " << c.triangle << " feature " << c.feature << " point (" << c.point.transpose() << ") normal ("
      << c.normal.transpose() << ") overlap " << c.overlap;
  return s.str();
}

/// The documented invariants of every contact: indices in range, the feature belongs
/// to the triangle, the point lies on it, a unit normal from the point toward the
/// centre, overlap = radius - |centre - point| > 0, and each feature at most once.
void check_contacts(const TriangleMesh& m, const Vec3& centre, double radius, const std::vector<MeshContact>& out) {
  INFO(describe(out));
  const auto T = static_cast<std::int64_t>(m.triangle_count());
  const auto E = static_cast<std::int64_t>(m.edge_count());
  const auto V = static_cast<std::int64_t>(m.vertices().size());
  std::set<std::int64_t> features;
  for (const auto& c : out) {
    REQUIRE(c.triangle >= 0);
    REQUIRE(c.triangle < T);
    const auto t = static_cast<std::size_t>(c.triangle);
    CHECK(c.feature >= 0);
    CHECK(c.feature < T + E + V);
    if (c.feature < T) {
      CHECK(c.feature == c.triangle);
    } else if (c.feature < T + E) {
      const auto& e = m.triangle_edges(t);
      CHECK(std::find(e.begin(), e.end(), static_cast<Index>(c.feature - T)) != e.end());
    } else {
      const auto& tv = m.triangles()[t];
      CHECK(std::find(tv.begin(), tv.end(), static_cast<Index>(c.feature - T - E)) != tv.end());
    }
    CHECK(features.insert(c.feature).second);  // each feature once
    CHECK(reference_distance2(m, t, c.point) <= 1e-24);
    CHECK(c.overlap > 0);
    CHECK(c.overlap <= radius);
    CHECK_THAT(c.normal.norm(), WithinAbs(1.0, 1e-12));
    const double dist = (centre - c.point).norm();
    CHECK_THAT(dist, WithinAbs(radius - c.overlap, 1e-12));
    if (dist > 1e-9) CHECK(((centre - c.point) / dist - c.normal).norm() <= 1e-9);
  }
}

std::vector<MeshContact> contacts(const TriangleMesh& m, const Vec3& centre, double radius,
                                  const std::vector<Index>& candidates) {
  std::vector<MeshContact> out;
  firn::sphere_mesh_contacts(m, centre, radius, candidates, out);
  check_contacts(m, centre, radius, out);
  return out;
}

std::vector<MeshContact> contacts(const TriangleMesh& m, const Vec3& centre, double radius) {
  return contacts(m, centre, radius, all_triangles(m));
}

/// Exactly one contact, with this normal and overlap.
void check_one(const TriangleMesh& m, const Vec3& centre, double radius, const Vec3& normal, double overlap) {
  const auto out = contacts(m, centre, radius);
  INFO("centre (" << centre.transpose() << ") radius " << radius << "\n" << describe(out));
  REQUIRE(out.size() == 1);
  CHECK((out[0].normal - normal).norm() <= 1e-9);
  CHECK_THAT(out[0].overlap, WithinAbs(overlap, 1e-12));
}

}  // namespace

// =========================================================================================
// 1. closest_point_on_triangle
// =========================================================================================

TEST_CASE("closest point on a triangle: face, each edge, each corner", "[mesh]") {
  // A right triangle of 10 mm, turned into a general orientation and moved.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 o(0.013, -0.021, 0.4);
  const std::array<Vec3, 3> v = {o + R * Vec3(0, 0, 0), o + R * Vec3(0.01, 0, 0), o + R * Vec3(0.002, 0.008, 0)};
  const Vec3 n = (v[1] - v[0]).cross(v[2] - v[0]).normalized();
  const Vec3 g = (v[0] + v[1] + v[2]) / 3;
  // Outward in-plane unit normal of edge k (corners k, k+1).
  auto outward = [&](int k) {
    const Vec3 e = v[(k + 1) % 3] - v[k];
    Vec3 u = n.cross(e).normalized();
    if (u.dot(v[(k + 2) % 3] - v[k]) > 0) u = -u;
    return u;
  };
  for (const double h : {0.0, 0.003, -0.002}) {
    CAPTURE(h);
    {
      const ClosestPoint cp = firn::closest_point_on_triangle(g + h * n, v[0], v[1], v[2]);
      INFO(describe(cp));
      CHECK(cp.feature == TriangleFeature::face);
      CHECK(cp.local == 0);
      CHECK((cp.point - g).norm() <= 1e-15);
      CHECK_THAT(cp.distance2, WithinAbs(h * h, 1e-18));
    }
    for (int k = 0; k < 3; ++k) {
      CAPTURE(k);
      // Beyond edge k, over a point 30 % along it.
      const Vec3 foot = v[k] + 0.3 * (v[(k + 1) % 3] - v[k]);
      const double s = 0.002;
      const ClosestPoint ce = firn::closest_point_on_triangle(foot + s * outward(k) + h * n, v[0], v[1], v[2]);
      {
        INFO("beyond edge: " << describe(ce));
        CHECK(ce.feature == TriangleFeature::edge);
        CHECK(ce.local == k);
        CHECK((ce.point - foot).norm() <= 1e-15);
        CHECK_THAT(ce.distance2, WithinAbs(s * s + h * h, 1e-18));
      }
      // Beyond corner k, inside its normal cone (between the outward normals of its edges).
      const Vec3 dir = (outward(k) + outward((k + 2) % 3)).normalized();
      const ClosestPoint cv = firn::closest_point_on_triangle(v[k] + s * dir + h * n, v[0], v[1], v[2]);
      {
        INFO("beyond corner: " << describe(cv));
        CHECK(cv.feature == TriangleFeature::vertex);
        CHECK(cv.local == k);
        CHECK((cv.point - v[k]).norm() <= 1e-15);
        CHECK_THAT(cv.distance2, WithinAbs(s * s + h * h, 1e-18));
      }
      // Straight above corner k and above the middle of edge k.
      const ClosestPoint av = firn::closest_point_on_triangle(v[k] + 0.004 * n, v[0], v[1], v[2]);
      {
        INFO("above corner: " << describe(av));
        CHECK(av.feature == TriangleFeature::vertex);
        CHECK(av.local == k);
      }
      const Vec3 mid = 0.5 * (v[k] + v[(k + 1) % 3]);
      const ClosestPoint ae = firn::closest_point_on_triangle(mid + 0.004 * n, v[0], v[1], v[2]);
      {
        INFO("above edge middle: " << describe(ae));
        CHECK(ae.feature == TriangleFeature::edge);
        CHECK(ae.local == k);
        CHECK((ae.point - mid).norm() <= 1e-15);
      }
    }
  }
}

TEST_CASE("closest point on a triangle snaps to a shared edge or corner from both triangles", "[mesh]") {
  // Two triangles (a, b, c) and (c, b, d) sharing edge b-c in a tilted plane: a point whose
  // projection lies on b-c is on edge 1 of the first and edge 0 of the second.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Vec3(-0.3, 0.8, 0.5).normalized()).toRotationMatrix();
  const Vec3 o(-0.37, 0.11, 0.023);
  const Vec3 a = o + R * Vec3(0, 0, 0), b = o + R * Vec3(0.0071, -0.0013, 0), c = o + R * Vec3(0.0023, 0.0093, 0),
             d = o + R * Vec3(0.0113, 0.0077, 0);
  const Vec3 n = (b - a).cross(c - a).normalized();
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const double t = 0.01 + 0.98 * u(rng), h = (u(rng) - 0.5) * 0.01;
    const Vec3 foot = b + t * (c - b);
    const Vec3 p = foot + h * n;
    const ClosestPoint c1 = firn::closest_point_on_triangle(p, a, b, c);
    const ClosestPoint c2 = firn::closest_point_on_triangle(p, c, b, d);
    INFO("t " << t << " h " << h << "\nfirst: " << describe(c1) << "\nsecond: " << describe(c2));
    CHECK(c1.feature == TriangleFeature::edge);
    CHECK(c1.local == 1);
    CHECK(c2.feature == TriangleFeature::edge);
    CHECK(c2.local == 0);
    CHECK((c1.point - foot).norm() <= 1e-14);
    CHECK((c2.point - foot).norm() <= 1e-14);
    CHECK_THAT(c1.distance2, WithinAbs(h * h, 1e-16 * (1 + h * h)));
  }
  // A point just inside the first triangle, well within 1e-9 of the edge's size from it, snaps too.
  const Vec3 inward = (a - 0.5 * (b + c)).normalized();
  const Vec3 near_edge = 0.5 * (b + c) + 1e-14 * inward + 0.002 * n;
  const ClosestPoint ci = firn::closest_point_on_triangle(near_edge, a, b, c);
  INFO("1e-14 m inside edge b-c: " << describe(ci));
  CHECK(ci.feature == TriangleFeature::edge);
  CHECK(ci.local == 1);
  // ... while 1e-6 m (1e-4 of the edge) inside is the face.
  const ClosestPoint cf = firn::closest_point_on_triangle(0.5 * (b + c) + 1e-6 * inward + 0.002 * n, a, b, c);
  INFO("1e-6 m inside edge b-c: " << describe(cf));
  CHECK(cf.feature == TriangleFeature::face);
  // Straight above the shared corner b: corner 1 of the first, corner 1 of the second.
  const ClosestPoint v1 = firn::closest_point_on_triangle(b + 0.003 * n, a, b, c);
  const ClosestPoint v2 = firn::closest_point_on_triangle(b + 0.003 * n, c, b, d);
  INFO("above b: " << describe(v1) << " / " << describe(v2));
  CHECK(v1.feature == TriangleFeature::vertex);
  CHECK(v1.local == 1);
  CHECK(v2.feature == TriangleFeature::vertex);
  CHECK(v2.local == 1);
}

TEST_CASE("closest point on a triangle equals the exact reference and a dense sampling", "[mesh]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // Acute, obtuse, and very elongated triangles about 1 cm in size.
  std::vector<std::array<Vec3, 3>> triangles = {
      {Vec3(0, 0, 0), Vec3(0.01, 0, 0), Vec3(0.004, 0.009, 0.001)},
      {Vec3(0.002, -0.001, 0.003), Vec3(0.012, 0.001, -0.002), Vec3(0.011, 0.0015, 0.0)},
      {Vec3(-0.005, 0.003, 0.002), Vec3(0.004, -0.006, 0.001), Vec3(0.001, 0.004, -0.007)},
      {Vec3(0.0, 0.0, 0.0), Vec3(0.01, 0.0, 0.0), Vec3(0.005, 0.0003, 0.0)},
  };
  const int n = 160;
  int count = 0;
  for (const auto& tri : triangles) {
    const Vec3 &a = tri[0], &b = tri[1], &c = tri[2];
    const double edge = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const double h = edge / n;  // no point of the triangle is farther than this from a sample
    const Vec3 centre = (a + b + c) / 3;
    for (int i = 0; i < 50; ++i, ++count) {
      const Vec3 p = centre + 0.012 * Vec3(u(rng), u(rng), u(rng));
      const ClosestPoint cp = firn::closest_point_on_triangle(p, a, b, c);
      INFO("triangle " << count / 50 << " p (" << p.transpose() << ") " << describe(cp));
      REQUIRE(std::isfinite(cp.distance2));
      REQUIRE(cp.point.allFinite());
      const double d = std::sqrt(cp.distance2);
      const double sampled = std::sqrt(sampled_distance2(p, a, b, c, n));
      CHECK(d <= sampled + 1e-12);
      CHECK(d >= sampled - h);
      CHECK_THAT(cp.distance2, WithinAbs(reference_distance2(p, a, b, c), 1e-16 * (1 + cp.distance2)));
      CHECK_THAT((p - cp.point).squaredNorm(), WithinAbs(cp.distance2, 1e-18));
      CHECK(reference_distance2(cp.point, a, b, c) <= 1e-26);  // the point is on the triangle
      // The feature agrees with the point.
      const std::array<Vec3, 3> v = {a, b, c};
      CHECK(cp.local >= 0);
      CHECK(cp.local <= 2);
      if (cp.feature == TriangleFeature::vertex) CHECK((cp.point - v[cp.local]).norm() <= 1e-15);
      if (cp.feature == TriangleFeature::edge)
        CHECK(segment_distance2(cp.point, v[cp.local], v[(cp.local + 1) % 3]) <= 1e-28);
      if (cp.feature == TriangleFeature::face) CHECK(cp.local == 0);
    }
  }
}

TEST_CASE("closest point on a degenerate-thin but valid triangle is finite and right", "[mesh]") {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<std::array<Vec3, 3>> slivers = {
      {Vec3(0, 0, 0), Vec3(0.01, 0, 0), Vec3(0.005, 1e-12, 0)},          // a sliver: height 1e-12 m
      {Vec3(0, 0, 0), Vec3(0.01, 0, 0), Vec3(1e-13, 1e-13, 0)},          // a needle: one side 1e-13 m
      {Vec3(0, 0, 0), Vec3(0.01, 0, 0), Vec3(0.02, 1e-11, 0)},           // nearly collinear, obtuse
  };
  for (const auto& tri : slivers) {
    for (int i = 0; i < 60; ++i) {
      const Vec3 p = Vec3(0.005, 0, 0) + 0.01 * Vec3(u(rng), u(rng), u(rng));
      const ClosestPoint cp = firn::closest_point_on_triangle(p, tri[0], tri[1], tri[2]);
      INFO("p (" << p.transpose() << ") " << describe(cp));
      REQUIRE(std::isfinite(cp.distance2));
      REQUIRE(cp.point.allFinite());
      CHECK(cp.distance2 >= 0);
      CHECK(cp.local >= 0);
      CHECK(cp.local <= 2);
      // Never farther than the nearest side, never closer than the exact distance (up to roundoff).
      const double sides = std::min({segment_distance2(p, tri[0], tri[1]), segment_distance2(p, tri[1], tri[2]),
                                     segment_distance2(p, tri[2], tri[0])});
      CHECK(cp.distance2 <= sides * (1 + 1e-9) + 1e-24);
      CHECK(std::sqrt(cp.distance2) >= std::sqrt(sides) - 1e-10);  // the sliver is within 1e-11 m of its sides
      CHECK_THAT((p - cp.point).squaredNorm(), WithinAbs(cp.distance2, 1e-15 * (1 + cp.distance2)));
    }
  }
}

// =========================================================================================
// 2. Construction and topology
// =========================================================================================

TEST_CASE("mesh construction joins duplicate vertices and builds the topology", "[mesh]") {
  // Two triangles of the unit square, given with 6 separate vertices; they share the diagonal.
  std::vector<Vec3> v = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0.1, 0.1, 0),
                         Vec3(0, 0, 0), Vec3(0.1, 0.1, 0), Vec3(0, 0.1, 0)};
  MeshReport report;
  const TriangleMesh m(v, {Tri{0, 1, 2}, Tri{3, 4, 5}}, "square", &report);
  CHECK(report.triangles_read == 2);
  CHECK(report.vertices_read == 6);
  CHECK(report.vertices_merged == 2);
  CHECK(report.degenerate_dropped == 0);
  REQUIRE(m.vertices().size() == 4);
  REQUIRE(m.triangle_count() == 2);
  CHECK(m.edge_count() == 5);
  // Every vertex position kept, once each.
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0.1, 0.1, 0), Vec3(0, 0.1, 0)})
    CHECK(std::count(m.vertices().begin(), m.vertices().end(), x) == 1);
  // The triangles keep their corners (positions) and winding.
  CHECK(m.corner(0, 0) == Vec3(0, 0, 0));
  CHECK(m.corner(0, 1) == Vec3(0.1, 0, 0));
  CHECK(m.corner(0, 2) == Vec3(0.1, 0.1, 0));
  CHECK(m.corner(1, 0) == Vec3(0, 0, 0));
  CHECK(m.corner(1, 1) == Vec3(0.1, 0.1, 0));
  CHECK(m.corner(1, 2) == Vec3(0, 0.1, 0));
  // The diagonal is edge 2 of triangle 0 (corners 2, 0) and edge 0 of triangle 1 (corners 0, 1).
  const Index diagonal = m.triangle_edges(0)[2];
  CHECK(m.triangle_edges(1)[0] == diagonal);
  const auto shared = m.edge_triangles(diagonal);
  REQUIRE(shared.size() == 2);
  CHECK(std::set<Index>(shared.begin(), shared.end()) == std::set<Index>{0, 1});
  int boundary = 0;
  std::set<Index> edge_ids;
  for (std::size_t t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      const Index e = m.triangle_edges(t)[k];
      CHECK(e >= 0);
      CHECK(static_cast<std::size_t>(e) < m.edge_count());
      edge_ids.insert(e);
      if (e != diagonal) {
        CHECK(m.edge_triangles(e).size() == 1);
        CHECK(m.edge_triangles(e)[0] == static_cast<Index>(t));
        ++boundary;
      }
    }
  CHECK(boundary == 4);
  CHECK(edge_ids.size() == 5);
  // Vertex -> triangles: the diagonal's ends are in both, the others in one.
  for (std::size_t i = 0; i < m.vertices().size(); ++i) {
    const Vec3& x = m.vertices()[i];
    const bool on_diagonal = x == Vec3(0, 0, 0) || x == Vec3(0.1, 0.1, 0);
    CAPTURE(i, x.transpose());
    CHECK(m.vertex_triangles(static_cast<Index>(i)).size() == (on_diagonal ? 2u : 1u));
  }
  CHECK(m.lower() == Vec3(0, 0, 0));
  CHECK(m.upper() == Vec3(0.1, 0.1, 0));
  // Normal by winding, areas, projected areas (half the sum for an open surface).
  CHECK((m.normal(0) - Vec3(0, 0, 1)).norm() <= 1e-15);
  CHECK((m.normal(1) - Vec3(0, 0, 1)).norm() <= 1e-15);
  CHECK_THAT(m.area(0), WithinAbs(0.005, 1e-17));
  CHECK_THAT(m.projected_area(Vec3(0, 0, 1)), WithinAbs(0.005, 1e-17));
  CHECK_THAT(m.projected_area(Vec3(1, 0, 0)), WithinAbs(0.0, 1e-17));
}

TEST_CASE("mesh construction drops zero-area triangles and counts them", "[mesh]") {
  std::vector<Vec3> v = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0.1, 0.1, 0), Vec3(0, 0.1, 0),
                         Vec3(0.2, 0, 0), Vec3(0.1, 0.1, 0) /* duplicate of 2 */};
  MeshReport report;
  const TriangleMesh m(v,
                       {Tri{0, 1, 2}, Tri{0, 0, 1} /* repeated index */, Tri{0, 2, 3}, Tri{0, 1, 4} /* collinear */,
                        Tri{2, 5, 3} /* two corners joined by the merge */},
                       "cleaning", &report);
  CHECK(report.triangles_read == 5);
  CHECK(report.degenerate_dropped == 3);
  CHECK(report.vertices_merged == 1);
  REQUIRE(m.triangle_count() == 2);
  for (std::size_t t = 0; t < m.triangle_count(); ++t) CHECK(m.area(t) > 0);
  CHECK(m.edge_count() == 5);
}

TEST_CASE("mesh construction rejects bad input with a message naming it", "[mesh]") {
  const std::vector<Vec3> good = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0)};
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  SECTION("non-finite coordinates") {
    for (const Vec3& bad : {Vec3(nan, 0, 0), Vec3(0, inf, 0), Vec3(0, 0, -inf)}) {
      std::vector<Vec3> v = good;
      v[1] = bad;
      const Thrown msg = thrown_by([&] { TriangleMesh m(v, {Tri{0, 1, 2}}, "scoop_tool"); });
      INFO(msg.message);
      CHECK(msg.firn_error);
      CHECK(contains(msg.message, "scoop_tool"));
    }
  }
  SECTION("index out of range") {
    for (const Tri t : {Tri{0, 1, 3}, Tri{-1, 1, 2}, Tri{0, 1000000, 2}}) {
      const Thrown msg = thrown_by([&] { TriangleMesh m(good, {t}, "blade.obj"); });
      INFO(msg.message);
      CHECK(msg.firn_error);
      CHECK(contains(msg.message, "blade.obj"));
    }
  }
  SECTION("no triangles") {
    const Thrown none = thrown_by([&] { TriangleMesh m(good, {}, "empty_tool"); });
    INFO(none.message);
    CHECK(none.firn_error);
    CHECK(contains(none.message, "empty_tool"));
    // Only zero-area triangles: none left after cleaning.
    const Thrown flat = thrown_by([&] { TriangleMesh m(good, {Tri{0, 0, 1}, Tri{2, 2, 2}}, "flat_tool"); });
    INFO(flat.message);
    CHECK(flat.firn_error);
    CHECK(contains(flat.message, "flat_tool"));
  }
}

TEST_CASE("closed box: normals, areas and projected areas", "[mesh]") {
  SECTION("built in code, outward winding") {
    const TriangleMesh m = cube(0.01);
    REQUIRE(m.triangle_count() == 12);
    CHECK(m.vertices().size() == 8);
    CHECK(m.edge_count() == 18);
    for (std::size_t e = 0; e < m.edge_count(); ++e) CHECK(m.edge_triangles(static_cast<Index>(e)).size() == 2);
    for (std::size_t t = 0; t < 12; ++t) {
      const Vec3 g = (m.corner(t, 0) + m.corner(t, 1) + m.corner(t, 2)) / 3;
      const Vec3 n = m.normal(t);
      CHECK_THAT(n.norm(), WithinAbs(1.0, 1e-15));
      CHECK_THAT(n.dot(g.normalized()), WithinAbs(g.cwiseAbs().maxCoeff() / g.norm(), 1e-12));  // outward, axis-aligned
      CHECK_THAT(n.cwiseAbs().maxCoeff(), WithinAbs(1.0, 1e-15));
      CHECK_THAT(m.area(t), WithinAbs(0.0002, 1e-18));
    }
    CHECK_THAT(m.projected_area(Vec3(0, 0, 1)), WithinAbs(4e-4, 1e-17));
    CHECK_THAT(m.projected_area(Vec3(1, 0, 0)), WithinAbs(4e-4, 1e-17));
    CHECK_THAT(m.projected_area(Vec3(1, 1, 1).normalized()), WithinAbs(std::sqrt(3.0) * 4e-4, 1e-16));
  }
  SECTION("box.stl") {
    const TriangleMesh m = load_data("box.stl");
    REQUIRE(m.triangle_count() == 12);
    CHECK(m.vertices().size() == 8);
    CHECK(m.edge_count() == 18);
    double total = 0;
    for (std::size_t t = 0; t < 12; ++t) {
      CHECK_THAT(m.normal(t).norm(), WithinAbs(1.0, 1e-12));
      CHECK_THAT(m.normal(t).cwiseAbs().maxCoeff(), WithinAbs(1.0, 1e-12));
      total += m.area(t);
    }
    // float32 coordinates: 0.01 reads as 0.0099999998, areas within a relative 1e-7.
    CHECK_THAT(total, WithinAbs(6 * 4e-4, 6 * 4e-4 * 1e-7));
    CHECK_THAT(m.projected_area(Vec3(0, 0, 1)), WithinAbs(0.02 * 0.02, 4e-4 * 1e-7));
    CHECK_THAT(m.projected_area(Vec3(0, 1, 0)), WithinAbs(0.02 * 0.02, 4e-4 * 1e-7));
    CHECK((m.lower() - Vec3::Constant(-0.01)).norm() <= 1e-8);
    CHECK((m.upper() - Vec3::Constant(0.01)).norm() <= 1e-8);
  }
}

// =========================================================================================
// 3. Loading
// =========================================================================================

TEST_CASE("loading the plate from each format", "[mesh]") {
  for (const std::string name : {"plate.stl", "plate_binary.stl", "plate.obj", "plate.ply"}) {
    DYNAMIC_SECTION(name) {
      MeshReport report;
      const TriangleMesh m = load_data(name, 1.0, &report);
      CHECK(report.triangles_read == 2);
      CHECK(report.degenerate_dropped == 0);
      CHECK(m.triangle_count() == 2);
      CHECK(m.vertices().size() == 4);
      CHECK(m.edge_count() == 5);
      INFO("lower (" << m.lower().transpose() << ") upper (" << m.upper().transpose() << ")");
      CHECK((m.lower() - Vec3(-0.05, -0.05, 0)).norm() <= 1e-8);
      CHECK((m.upper() - Vec3(0.05, 0.05, 0)).norm() <= 1e-8);
      CHECK_THAT(m.area(0) + m.area(1), WithinAbs(0.01, 1e-9));
    }
  }
  SECTION("millimetres with scale 0.001") {
    const TriangleMesh m = load_data("plate_mm.stl", 0.001);
    CHECK(m.triangle_count() == 2);
    CHECK(m.vertices().size() == 4);
    INFO("lower (" << m.lower().transpose() << ") upper (" << m.upper().transpose() << ")");
    CHECK((m.lower() - Vec3(-0.05, -0.05, 0)).norm() <= 1e-8);
    CHECK((m.upper() - Vec3(0.05, 0.05, 0)).norm() <= 1e-8);
  }
  SECTION("zero-area triangles dropped and counted") {
    MeshReport report;
    const TriangleMesh m = load_data("degenerate.obj", 1.0, &report);
    CHECK(report.degenerate_dropped == 3);
    CHECK(report.triangles_read == 5);
    CHECK(m.triangle_count() == 2);
  }
}

TEST_CASE("loading errors name the file", "[mesh]") {
  SECTION("missing file") {
    const std::string path = mesh_file("no_such_mesh.stl");
    const Thrown msg = thrown_by([&] { TriangleMesh::load(path); });
    INFO(msg.message);
    CHECK(msg.firn_error);
    CHECK(contains(msg.message, path));
  }
  for (const std::string name : {"not_a_mesh.stl", "points_only.obj", "nan.stl"}) {
    DYNAMIC_SECTION(name) {
      const std::string path = mesh_file(name);
      INFO("test data file " << path);
      REQUIRE(std::filesystem::exists(path));
      const Thrown msg = thrown_by([&] { TriangleMesh::load(path); });
      INFO(msg.message);
      CHECK(msg.firn_error);
      CHECK(contains(msg.message, name));
    }
  }
}

// Malformed files of every format Firn is tested with, written here: each must give a
// firn::Error naming the file, its format and the reason, never abort the process. Debian's
// assimp asserts (abort, exit 134) when its triangulation meets a face without vertices,
// which a 'comment' line inside a PLY's face list becomes.
TEST_CASE("malformed meshes of each format give an error naming file, format and reason", "[mesh]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("firn_test_mesh_malformed_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir / name, std::ios::binary) << bytes;
    return (dir / name).string();
  };
  auto le = [](auto x) { return std::string(reinterpret_cast<const char*>(&x), sizeof x); };  // x86: little-endian
  const std::string ply_head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  std::string bin_head = ply_head;
  bin_head.replace(bin_head.find("ascii"), 5, "binary_little_endian");
  std::string bin_vertices;
  for (float x : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) bin_vertices += le(x);
  auto bin_face = [&](std::initializer_list<int> v) {
    std::string f(1, static_cast<char>(v.size()));
    for (int k : v) f += le(k);
    return f;
  };
  std::string stl_triangle;
  for (float x : {0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) stl_triangle += le(x);
  stl_triangle += le(std::uint16_t{0});
  struct Case {
    std::string name, bytes, format, reason;
  };
  const std::vector<Case> cases = {
      {"comment_in_faces.ply", ply_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\ncomment a scanner's note\n3 0 2 1\n",
       "PLY, ASCII", "line 14 is a 'comment' line among the data"},
      {"index_out_of_range.ply", ply_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 9\n", "PLY, ASCII",
       "out of range"},
      {"empty_face.ply", bin_head + bin_vertices + bin_face({}) + bin_face({0, 1, 2}), "PLY, binary",
       "face 1 of 2 has no vertices"},
      {"index_out_of_range_binary.ply", bin_head + bin_vertices + bin_face({0, 1, 2}) + bin_face({0, 1, 7}),
       "PLY, binary", "out of range"},
      {"truncated_binary.ply", bin_head + bin_vertices + bin_face({0, 1, 2}), "PLY, binary", "out of range"},
      {"index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "OBJ", "vertex index out of range"},
      {"index_zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "OBJ", "Invalid face index"},
      {"truncated_ascii.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n", "STL, ASCII",
       "Cannot parse"},
      {"letters_ascii.stl",
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex a b c\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
       "endsolid x\n",
       "STL, ASCII", "Cannot parse"},
      {"truncated_binary.stl", std::string(80, '\0') + le(std::uint32_t{5}) + stl_triangle, "STL, binary",
       "Failed to determine STL storage representation"},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const std::string path = write(c.name, c.bytes);
      const Thrown msg = thrown_by([&] { TriangleMesh::load(path); });
      INFO(msg.message);
      CHECK(msg.firn_error);
      CHECK(contains(msg.message, "mesh file '" + path + "' (" + c.format + ") could not be read: "));
      CHECK(contains(msg.message, c.reason));
    }
  }
  std::error_code error;
  fs::remove_all(dir, error);
}

// =========================================================================================
// 4. Rigid transform
// =========================================================================================

TEST_CASE("transform moves the vertices rigidly and keeps the topology", "[mesh]") {
  // A closed tetrahedron with an asymmetric bounding box [0, 0.2] x [0, 0.1] x [0, 0.05].
  const std::vector<Vec3> v = {Vec3(0, 0, 0), Vec3(0.2, 0, 0), Vec3(0, 0.1, 0), Vec3(0, 0, 0.05)};
  const std::vector<Tri> t = {Tri{0, 2, 1}, Tri{0, 1, 3}, Tri{1, 2, 3}, Tri{0, 3, 2}};
  const TriangleMesh before(v, t, "tetra");
  SECTION("quarter turn about z and an offset") {
    TriangleMesh m = before;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(firn::pi / 2, Vec3::UnitZ()).toRotationMatrix();
    m.transform(R, Vec3(1, 2, 3));
    INFO("lower (" << m.lower().transpose() << ") upper (" << m.upper().transpose() << ")");
    CHECK((m.lower() - Vec3(0.9, 2.0, 3.0)).norm() <= 1e-12);
    CHECK((m.upper() - Vec3(1.0, 2.2, 3.05)).norm() <= 1e-12);
  }
  SECTION("general rotation") {
    TriangleMesh m = before;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.83, Vec3(0.2, -0.7, 0.4).normalized()).toRotationMatrix();
    const Vec3 offset(-0.3, 0.05, 1.7);
    m.transform(R, offset);
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Vec3 x = R * before.vertices()[i] + offset;
      CHECK((m.vertices()[i] - x).norm() <= 1e-14);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    CHECK((m.lower() - lo).norm() <= 1e-14);
    CHECK((m.upper() - hi).norm() <= 1e-14);
    // Topology and intrinsic geometry unchanged; normals turn with the body.
    CHECK(m.triangles() == before.triangles());
    REQUIRE(m.edge_count() == before.edge_count());
    for (std::size_t k = 0; k < m.triangle_count(); ++k) {
      CHECK(m.triangle_edges(k) == before.triangle_edges(k));
      CHECK_THAT(m.area(k), WithinAbs(before.area(k), 1e-15));
      CHECK((m.normal(k) - R * before.normal(k)).norm() <= 1e-12);
    }
    for (std::size_t e = 0; e < m.edge_count(); ++e) {
      const auto a = m.edge_triangles(static_cast<Index>(e)), b = before.edge_triangles(static_cast<Index>(e));
      CHECK(std::vector<Index>(a.begin(), a.end()) == std::vector<Index>(b.begin(), b.end()));
    }
    for (std::size_t i = 0; i < m.vertices().size(); ++i) {
      const auto a = m.vertex_triangles(static_cast<Index>(i)), b = before.vertex_triangles(static_cast<Index>(i));
      CHECK(std::vector<Index>(a.begin(), a.end()) == std::vector<Index>(b.begin(), b.end()));
    }
    const Vec3 axis = Vec3(0.3, 0.5, -0.8).normalized();
    CHECK_THAT(m.projected_area(R * axis), WithinAbs(before.projected_area(axis), 1e-15));
    // An index built afterwards finds the moved triangles.
    m.build_index(0.01);
    std::vector<Index> near;
    m.triangles_near(R * Vec3(0.05, 0.02, 0.01) + offset, 0.03, near);
    std::vector<Index> want;
    for (std::size_t k = 0; k < m.triangle_count(); ++k)
      if (reference_distance2(m, k, R * Vec3(0.05, 0.02, 0.01) + offset) < 0.03 * 0.03) want.push_back(Index(k));
    CHECK(near == want);
  }
}

// =========================================================================================
// 5. Spatial index
// =========================================================================================

namespace {

/// triangles_near() appends exactly the triangles closer than `reach`, ascending, each
/// once. Triangles within a relative 1e-12 of the reach may go either way.
void check_index(TriangleMesh& m, const std::vector<Vec3>& queries, const std::vector<double>& cells,
                 const std::vector<double>& reaches, std::size_t min_found) {
  const double max_reach = *std::max_element(reaches.begin(), reaches.end()) * (1 + 1e-12);
  // Brute force once per query: (triangle, distance) of all triangles within the largest
  // reach, ascending; a triangle's bounding box skips the far ones.
  std::vector<Vec3> box_lo(m.triangle_count()), box_hi(m.triangle_count());
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    box_lo[t] = m.corner(t, 0).cwiseMin(m.corner(t, 1)).cwiseMin(m.corner(t, 2));
    box_hi[t] = m.corner(t, 0).cwiseMax(m.corner(t, 1)).cwiseMax(m.corner(t, 2));
  }
  std::vector<std::vector<std::pair<Index, double>>> near(queries.size());
  for (std::size_t q = 0; q < queries.size(); ++q)
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      const Vec3& p = queries[q];
      if ((box_lo[t] - p).cwiseMax(p - box_hi[t]).cwiseMax(0.0).norm() >= max_reach) continue;
      const double d = std::sqrt(reference_distance2(m, t, p));
      if (d < max_reach) near[q].emplace_back(Index(t), d);
    }
  for (const double cell : cells) {
    m.build_index(cell);
    CHECK(m.has_index());
    for (const double reach : reaches) {
      std::size_t found = 0, failures = 0;
      for (std::size_t q = 0; q < queries.size() && failures < 3; ++q) {
        std::vector<Index> out = {-7};  // appended to, not replaced
        m.triangles_near(queries[q], reach, out);
        const bool appended = !out.empty() && out[0] == -7;
        if (appended) out.erase(out.begin());
        const bool ascending = std::adjacent_find(out.begin(), out.end(), std::greater_equal<Index>()) == out.end();
        std::vector<Index> missing, extra;
        for (auto [t, d] : near[q])
          if (d < reach * (1 - 1e-12) && std::find(out.begin(), out.end(), t) == out.end()) missing.push_back(t);
        for (Index t : out) {
          auto it = std::lower_bound(near[q].begin(), near[q].end(), std::make_pair(t, -1.0));
          if (it == near[q].end() || it->first != t || it->second >= reach * (1 + 1e-12)) extra.push_back(t);
        }
        found += out.size();
        if (!(appended && ascending && missing.empty() && extra.empty())) {
          ++failures;
          std::ostringstream s;
          s.precision(17);
          s << "cell " << cell << " reach " << reach << " query (" << queries[q].transpose() << "): " << out.size()
            << " listed, appended " << appended << ", ascending & unique " << ascending << ", " << missing.size()
            << " missing";
          if (!missing.empty()) {
            auto it = std::lower_bound(near[q].begin(), near[q].end(), std::make_pair(missing[0], -1.0));
            s << " (first " << missing[0] << " at " << it->second << " m)";
          }
          s << ", " << extra.size() << " extra";
          if (!extra.empty())
            s << " (first " << extra[0] << " at "
              << (extra[0] >= 0 && std::size_t(extra[0]) < m.triangle_count()
                      ? std::sqrt(reference_distance2(m, std::size_t(extra[0]), queries[q]))
                      : -1.0)
              << " m)";
          FAIL_CHECK(s.str());
        }
      }
      CAPTURE(cell, reach);
      CHECK(failures == 0);
      if (reach == reaches.back()) CHECK(found >= min_found);  // the case really finds triangles
    }
  }
}

std::vector<Vec3> random_points(std::size_t n, const Vec3& lo, const Vec3& hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> p(n);
  for (auto& x : p)
    for (int a = 0; a < 3; ++a) x[a] = lo[a] + (hi[a] - lo[a]) * u(rng);
  return p;
}

}  // namespace

TEST_CASE("spatial index equals brute force on a box", "[mesh]") {
  TriangleMesh m = cube(0.01);
  CHECK(!m.has_index());
  check_index(m, random_points(500, Vec3::Constant(-0.03), Vec3::Constant(0.03), 1), {1e-5, 0.004, 0.05, 10.0},
              {0.001, 0.005, 0.02}, 500);
}

TEST_CASE("spatial index equals brute force on a fine plate of 20,000 triangles", "[mesh]") {
  TriangleMesh m = grid_plate(0.1, 100, 0.3, true, 3);
  REQUIRE(m.triangle_count() == 20000);
  check_index(m, random_points(500, Vec3(-0.06, -0.06, -0.004), Vec3(0.06, 0.06, 0.004), 2), {1e-5, 1e-3, 0.02, 1.0},
              {2e-4, 1.5e-3, 0.006}, 20000);
}

TEST_CASE("spatial index equals brute force with one huge triangle among many small ones", "[mesh]") {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> v = {Vec3(-5, -5, 0.001), Vec3(5, -5, -0.001), Vec3(0, 6, 0.0)};
  std::vector<Tri> t = {Tri{0, 1, 2}};
  for (int i = 0; i < 2000; ++i) {
    const Vec3 c = 0.05 * Vec3(u(rng), u(rng), u(rng));
    const auto k = static_cast<Index>(v.size());
    for (int j = 0; j < 3; ++j) v.push_back(c + 1e-3 * Vec3(u(rng), u(rng), u(rng)));
    t.push_back({k, Index(k + 1), Index(k + 2)});
  }
  TriangleMesh m(std::move(v), t, "huge and small");
  REQUIRE(m.triangle_count() == 2001);
  std::vector<Vec3> q = random_points(400, Vec3::Constant(-0.06), Vec3::Constant(0.06), 5);
  for (const Vec3& x : random_points(100, Vec3(-4, -4, -0.02), Vec3(4, 4, 0.02), 6)) q.push_back(x);
  check_index(m, q, {1e-5, 1e-3, 0.05, 100.0}, {5e-4, 3e-3, 0.02}, 5000);
}

// =========================================================================================
// 6. Sphere-mesh contacts
// =========================================================================================

TEST_CASE("sphere on plate.obj: one contact wherever it rests", "[mesh]") {
  const TriangleMesh m = load_data("plate.obj");
  REQUIRE(m.triangle_count() == 2);
  const double r = 0.002, d = 1e-4, s = r - d;
  const double e = m.upper().x();  // the corner coordinate as stored (0.05 in float)
  // Interior, both candidate diagonals (one is the shared edge), the centre, the middle
  // of each side, each corner.
  const std::vector<Vec3> spots = {Vec3(0.0213, -0.0137, 0), Vec3(0.013, 0.013, 0), Vec3(0.013, -0.013, 0),
                                   Vec3(-0.031, 0.031, 0),   Vec3(0, 0, 0),         Vec3(e, 0, 0),
                                   Vec3(0, -e, 0),           Vec3(e, e, 0),         Vec3(-e, e, 0),
                                   Vec3(-e, -e, 0),          Vec3(e, -e, 0)};
  for (const Vec3& x : spots) {
    CAPTURE(x.transpose());
    check_one(m, x + Vec3(0, 0, s), r, Vec3::UnitZ(), d);
    check_one(m, x - Vec3(0, 0, s), r, -Vec3::UnitZ(), d);  // two-sided
  }
  // Beyond a side and beyond a corner of the square: one contact from the rim.
  check_one(m, Vec3(e + s * std::sqrt(0.5), 0.01, s * std::sqrt(0.5)), r, Vec3(1, 0, 1).normalized(), d);
  check_one(m, Vec3(e, e, 0) + s * Vec3(1, 1, 1).normalized(), r, Vec3(1, 1, 1).normalized(), d);
  check_one(m, Vec3(-e, e, 0) + s * Vec3(-1, 1, -1).normalized(), r, Vec3(-1, 1, -1).normalized(), d);
}

TEST_CASE("sphere on fan.obj: one contact above the shared centre, a spoke, an edge middle", "[mesh]") {
  const TriangleMesh m = load_data("fan.obj");
  REQUIRE(m.triangle_count() == 8);
  REQUIRE(m.vertices().size() == 9);
  const auto T = static_cast<std::int64_t>(m.triangle_count()), E = static_cast<std::int64_t>(m.edge_count());
  const double r = 0.002, d = 1e-4, s = r - d;
  const double e = m.upper().x();
  // The centre vertex: in all 8 triangles.
  Index centre = -1;
  for (std::size_t i = 0; i < m.vertices().size(); ++i)
    if (m.vertices()[i].norm() == 0) centre = Index(i);
  REQUIRE(centre >= 0);
  CHECK(m.vertex_triangles(centre).size() == 8);
  {
    const auto out = contacts(m, Vec3(0, 0, s), r);
    INFO(describe(out));
    REQUIRE(out.size() == 1);
    CHECK(out[0].feature == T + E + centre);  // the vertex
    CHECK((out[0].normal - Vec3::UnitZ()).norm() <= 1e-12);
    CHECK_THAT(out[0].overlap, WithinAbs(d, 1e-12));
  }
  check_one(m, Vec3(0, 0, -s), r, -Vec3::UnitZ(), d);
  // Above a spoke to an edge middle and to a corner (shared edges), above the edge middles, interior.
  for (const Vec3& x : {Vec3(0.02, 0, 0), Vec3(0, -0.031, 0), Vec3(0.02, 0.02, 0), Vec3(-0.017, 0.017, 0),
                        Vec3(e, 0, 0), Vec3(0, e, 0), Vec3(-e, 0, 0), Vec3(0.013, 0.004, 0), Vec3(e, e, 0)}) {
    CAPTURE(x.transpose());
    check_one(m, x + Vec3(0, 0, s), r, Vec3::UnitZ(), d);
  }
  // Above a spoke the contact is the shared edge.
  {
    const auto out = contacts(m, Vec3(0.02, 0, s), r);
    REQUIRE(out.size() == 1);
    CHECK(out[0].feature >= T);
    CHECK(out[0].feature < T + E);
    const auto tris = m.edge_triangles(static_cast<Index>(out[0].feature - T));
    CHECK(tris.size() == 2);
  }
}

TEST_CASE("sphere on a fine plate: one contact however many triangles it overlaps", "[mesh]") {
  // 0.2 mm squares under a 2 mm sphere: about 600 triangles within reach.
  const double r = 0.002, d = 1e-4, s = r - d;
  for (const bool irregular : {false, true}) {
    DYNAMIC_SECTION((irregular ? "jittered vertices, random diagonals" : "regular grid")) {
      const TriangleMesh m = grid_plate(0.01, 50, irregular ? 0.3 : 0.0, irregular, 8);
      REQUIRE(m.triangle_count() == 5000);
      // Over a grid vertex (6 or more triangles), a grid line, a diagonal, a square's interior.
      for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.0004, 0.0006, 0), Vec3(0.0011, 0.0006, 0), Vec3(0.0011, 0.0011, 0),
                            Vec3(0.00123, 0.00071, 0), Vec3(-0.0021, 0.0013, 0)}) {
        CAPTURE(x.transpose());
        check_one(m, x + Vec3(0, 0, s), r, Vec3::UnitZ(), d);
        check_one(m, x - Vec3(0, 0, s), r, -Vec3::UnitZ(), d);
        // A deep overlap too: half the radius.
        check_one(m, x + Vec3(0, 0, 0.5 * r), r, Vec3::UnitZ(), 0.5 * r);
      }
    }
  }
}

TEST_CASE("sphere on ridge.obj: one contact on the ridge and on each slope", "[mesh]") {
  const TriangleMesh m = load_data("ridge.obj");
  REQUIRE(m.triangle_count() == 4);
  const double r = 0.002, d = 1e-4, s = r - d;
  const double top = m.upper().z();
  const double ymid = 0.5 * (m.lower().y() + m.upper().y());
  CHECK_THAT(top, WithinAbs(0.01, 1e-8));
  CHECK_THAT(m.upper().y() - m.lower().y(), WithinAbs(0.1, 1e-8));
  CHECK_THAT(m.upper().x(), WithinAbs(0.05, 1e-8));
  CHECK_THAT(m.lower().x(), WithinAbs(-0.05, 1e-8));
  // The slopes' upward normals, from the mesh (30 degrees from vertical).
  Vec3 right = Vec3::Zero(), left = Vec3::Zero();
  for (std::size_t t = 0; t < 4; ++t) {
    Vec3 n = m.normal(t);
    if (n.z() < 0) n = -n;
    const Vec3 g = (m.corner(t, 0) + m.corner(t, 1) + m.corner(t, 2)) / 3;
    (g.x() > 0 ? right : left) = n;
  }
  CHECK((right - Vec3(0.5, 0, std::sqrt(0.75))).norm() <= 1e-6);
  CHECK((left - Vec3(-0.5, 0, std::sqrt(0.75))).norm() <= 1e-6);
  // A ridge vertex (on the ridge line) and the plane of each slope through it, from the stored coordinates.
  Vec3 ridge = Vec3::Zero();
  for (const Vec3& x : m.vertices())
    if (x.z() == top) ridge = x;
  CHECK_THAT(ridge.x(), WithinAbs(0.0, 1e-9));
  auto on_slope = [&](const Vec3& n, double x, double y) {
    return Vec3(x, y, ridge.z() - (n.x() * (x - ridge.x()) + n.y() * (y - ridge.y())) / n.z());
  };
  for (const double y : {ymid, ymid + 0.0123, ymid - 0.031}) {
    CAPTURE(y);
    // Straight above the ridge, and leaning 15 degrees to one side (still in the edge's region).
    check_one(m, Vec3(ridge.x(), y, top + s), r, Vec3::UnitZ(), d);
    const Vec3 lean(std::sin(15 * firn::pi / 180), 0, std::cos(15 * firn::pi / 180));
    check_one(m, Vec3(ridge.x(), y, top) + s * lean, r, lean, d);
    check_one(m, Vec3(ridge.x(), y, top) + s * Vec3(-lean.x(), 0, lean.z()), r, Vec3(-lean.x(), 0, lean.z()), d);
    // Over each slope, near the ridge (the ridge within reach of the sphere) and further down.
    for (const double x : {0.0004, 0.02}) {
      CAPTURE(x);
      check_one(m, on_slope(right, ridge.x() + x, y) + s * right, r, right, d);
      check_one(m, on_slope(left, ridge.x() - x, y) + s * left, r, left, d);
    }
  }
}

TEST_CASE("sphere on box.stl: one contact beyond an edge, a corner, over a face", "[mesh]") {
  const TriangleMesh m = load_data("box.stl");
  REQUIRE(m.triangle_count() == 12);
  const double r = 0.002, d = 1e-4, s = r - d;
  const Vec3 hi = m.upper(), lo = m.lower();
  const Vec3 n101 = Vec3(1, 0, 1).normalized(), n111 = Vec3(1, 1, 1).normalized();
  check_one(m, Vec3(hi.x(), 0, hi.z()) + s * n101, r, n101, d);
  check_one(m, Vec3(hi.x(), 0.0031, hi.z()) + s * n101, r, n101, d);
  check_one(m, Vec3(lo.x(), -0.004, lo.z()) - s * n101, r, -n101, d);
  check_one(m, Vec3(0, hi.y(), lo.z()) + s * Vec3(0, 1, -1).normalized(), r, Vec3(0, 1, -1).normalized(), d);
  check_one(m, hi + s * n111, r, n111, d);
  check_one(m, lo - s * n111, r, -n111, d);
  check_one(m, Vec3(lo.x(), hi.y(), hi.z()) + s * Vec3(-1, 1, 1).normalized(), r, Vec3(-1, 1, 1).normalized(), d);
  // Over faces: near both possible diagonals, exactly on them, at the middle.
  for (const Vec3& x : {Vec3(0.003, 0.0031, 0), Vec3(0.003, -0.0031, 0), Vec3(0.004, 0.004, 0), Vec3(0.004, -0.004, 0),
                        Vec3(0, 0, 0), Vec3(1e-7, 2e-7, 0)}) {
    CAPTURE(x.transpose());
    check_one(m, Vec3(x.x(), x.y(), hi.z() + s), r, Vec3::UnitZ(), d);
    check_one(m, Vec3(x.x(), x.y(), lo.z() - s), r, -Vec3::UnitZ(), d);
    check_one(m, Vec3(hi.x() + s, x.x(), x.y()), r, Vec3::UnitX(), d);
  }
  // Near a corner but over the top face (the corner's edges within reach).
  check_one(m, Vec3(hi.x() - 0.0005, hi.y() - 0.0007, hi.z() + s), r, Vec3::UnitZ(), d);
}

TEST_CASE("sphere in a concave corner: one contact per face", "[mesh]") {
  // Floor z = 0, x in [0, 0.1]; wall x = 0, z in [0, 0.1]; both y in [-0.05, 0.05], sharing the corner line.
  const std::vector<Vec3> v = {Vec3(0, -0.05, 0), Vec3(0.1, -0.05, 0), Vec3(0.1, 0.05, 0), Vec3(0, 0.05, 0),
                               Vec3(0, 0.05, 0.1), Vec3(0, -0.05, 0.1)};
  const TriangleMesh m(v, {Tri{0, 1, 2}, Tri{0, 2, 3}, Tri{0, 3, 4}, Tri{0, 4, 5}}, "inside corner");
  const double r = 0.002;
  for (const double overlap : {1e-4, 0.8e-3 /* the corner line within reach too */}) {
    for (const double y : {0.0123, 0.0, -0.037}) {
      const double s = r - overlap;
      const Vec3 c(s, y, s);
      const auto out = contacts(m, c, r);
      INFO("overlap " << overlap << " y " << y << "\n" << describe(out));
      REQUIRE(out.size() == 2);
      const bool floor_first = out[0].normal.z() > 0.5;
      const MeshContact& floor = out[floor_first ? 0 : 1];
      const MeshContact& wall = out[floor_first ? 1 : 0];
      CHECK((floor.normal - Vec3::UnitZ()).norm() <= 1e-12);
      CHECK((wall.normal - Vec3::UnitX()).norm() <= 1e-12);
      CHECK_THAT(floor.overlap, WithinAbs(overlap, 1e-12));
      CHECK_THAT(wall.overlap, WithinAbs(overlap, 1e-12));
      CHECK((floor.point - Vec3(s, y, 0)).norm() <= 1e-12);
      CHECK((wall.point - Vec3(0, y, s)).norm() <= 1e-12);
    }
  }
  // Touching the floor only.
  check_one(m, Vec3(0.01, 0.0, r - 1e-4), r, Vec3::UnitZ(), 1e-4);
}

TEST_CASE("sphere contacts: none when not touching; point, overlap and candidates consistent", "[mesh]") {
  const TriangleMesh plate = grid_plate(0.01, 20);
  const double r = 0.002;
  CHECK(contacts(plate, Vec3(0.001, 0.002, r + 1e-9), r).empty());
  CHECK(contacts(plate, Vec3(0.001, 0.002, -r - 1e-9), r).empty());
  CHECK(contacts(plate, Vec3(0.0015, 0.002, r), r).empty());  // exactly touching: overlap 0 is no contact
  CHECK(contacts(plate, Vec3(0.005 + r + 1e-9, 0.0, 0.0), r).empty());  // beside the rim
  CHECK(contacts(plate, Vec3(0.3, 0.2, 0.1), r).empty());
  // No candidates, no contacts.
  std::vector<MeshContact> out;
  firn::sphere_mesh_contacts(plate, Vec3(0, 0, 0.001), r, std::vector<Index>{}, out);
  CHECK(out.empty());
  // Candidates from the index give the same contact as all triangles.
  TriangleMesh indexed = plate;
  indexed.build_index(0.001);
  for (const Vec3& c : {Vec3(0.0003, -0.0011, 0.0015), Vec3(0.0005, 0.0005, 0.001), Vec3(0.0049, 0.0049, 0.0003)}) {
    std::vector<Index> near;
    indexed.triangles_near(c, r, near);
    const auto a = contacts(indexed, c, r, near);
    const auto b = contacts(indexed, c, r);
    INFO("centre (" << c.transpose() << ")\nfrom the index: " << describe(a) << "\nfrom all: " << describe(b));
    REQUIRE(a.size() == 1);
    REQUIRE(b.size() == 1);
    CHECK(a[0].feature == b[0].feature);
    CHECK((a[0].point - b[0].point).norm() <= 1e-15);
    CHECK_THAT(a[0].overlap, WithinAbs(std::abs(r - c.z()), 1e-12));
    CHECK((a[0].point - Vec3(c.x(), c.y(), 0)).norm() <= 1e-12);
  }
}

TEST_CASE("sphere contacts on a finely triangulated plate at random positions", "[mesh]") {
  // A 20 mm plate of 0.5 mm squares with jittered vertices and random diagonals; spheres
  // of 2 mm anywhere near it: inside the rim exactly one contact, straight down or up;
  // beyond the rim one contact from the rim's nearest point; out of reach none.
  const TriangleMesh m = grid_plate(0.02, 40, 0.3, true, 12);
  const double half = 0.01, r = 0.002;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inside = 0, rim = 0, none = 0, failures = 0;
  for (int i = 0; i < 600 && failures < 5; ++i) {
    Vec3 c(0.012 * u(rng), 0.012 * u(rng), 0.0025 * u(rng));
    if (std::abs(c.z()) < 1e-6) continue;
    const Vec3 nearest(std::clamp(c.x(), -half, half), std::clamp(c.y(), -half, half), 0.0);
    const double dist = (c - nearest).norm();
    if (std::abs(dist - r) < 1e-9) continue;  // too close to call
    std::vector<MeshContact> out;
    firn::sphere_mesh_contacts(m, c, r, all_triangles(m), out);
    check_contacts(m, c, r, out);
    const std::size_t want = dist < r ? 1 : 0;
    bool ok = out.size() == want;
    if (ok && want == 1) {
      ok = (out[0].point - nearest).norm() <= 1e-12 && std::abs(out[0].overlap - (r - dist)) <= 1e-12 &&
           (out[0].normal - (c - nearest) / dist).norm() <= 1e-9;
      (nearest.head<2>() == c.head<2>() ? inside : rim) += 1;
    }
    if (want == 0) ++none;
    if (!ok) {
      ++failures;
      std::ostringstream s;
      s.precision(17);
      s << "centre (" << c.transpose() << "): want " << want << " contact at (" << nearest.transpose()
        << ") overlap " << r - dist << ", got " << describe(out);
      FAIL_CHECK(s.str());
    }
  }
  CHECK(failures == 0);
  CHECK(inside > 200);
  CHECK(rim > 10);
  CHECK(none > 20);
}

TEST_CASE("sphere contacts on a tessellated convex body: one contact at the nearest point", "[mesh]") {
  // A UV sphere of 20 mm radius, 64 x 32 facets (8 triangles meet at interior vertices'
  // neighbourhoods, 64 at each pole), touched from outside by 2 mm spheres anywhere.
  const double R = 0.02;
  const int nu = 64, nv = 32;
  std::vector<Vec3> v = {Vec3(0, 0, R), Vec3(0, 0, -R)};
  for (int j = 1; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = firn::pi * j / nv, ph = 2 * firn::pi * i / nu;
      v.emplace_back(R * std::sin(th) * std::cos(ph), R * std::sin(th) * std::sin(ph), R * std::cos(th));
    }
  auto ring = [&](int j, int i) { return Index(2 + (j - 1) * nu + (i % nu)); };
  std::vector<Tri> t;
  for (int i = 0; i < nu; ++i) {
    t.push_back({0, ring(1, i), ring(1, i + 1)});
    t.push_back({1, ring(nv - 1, i + 1), ring(nv - 1, i)});
    for (int j = 1; j < nv - 1; ++j) {
      t.push_back({ring(j, i), ring(j + 1, i), ring(j + 1, i + 1)});
      t.push_back({ring(j, i), ring(j + 1, i + 1), ring(j, i + 1)});
    }
  }
  const TriangleMesh m(std::move(v), t, "uv sphere");
  REQUIRE(m.triangle_count() == std::size_t(2 * nu * (nv - 1)));
  std::mt19937_64 rng(31);
  std::normal_distribution<double> g;
  int failures = 0;
  std::vector<Vec3> dirs = {Vec3::UnitZ(), -Vec3::UnitZ(), Vec3::UnitX(), Vec3(1, 1, 1).normalized()};
  for (int i = 0; i < 300; ++i) dirs.push_back(Vec3(g(rng), g(rng), g(rng)).normalized());
  for (const Vec3& dir : dirs) {
    if (failures >= 5) break;
    const Vec3 c = (R + 0.0015) * dir;
    double dmin2 = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < m.triangle_count(); ++k) dmin2 = std::min(dmin2, reference_distance2(m, k, c));
    const double dmin = std::sqrt(dmin2), overlap = 1e-4, r = dmin + overlap;
    std::vector<MeshContact> out;
    firn::sphere_mesh_contacts(m, c, r, all_triangles(m), out);
    check_contacts(m, c, r, out);
    if (out.size() != 1 || std::abs(out[0].overlap - overlap) > 1e-12) {
      ++failures;
      std::ostringstream s;
      s.precision(17);
      s << "centre (" << c.transpose() << ") radius " << r << ": want 1 contact, overlap " << overlap << ", got "
        << describe(out);
      FAIL_CHECK(s.str());
    }
  }
  CHECK(failures == 0);
}

TEST_CASE("sphere contacts: doubled and flipped triangles count once; centre on the surface", "[mesh]") {
  // The plate twice: the same two triangles again, and again with the winding flipped
  // (double-sided STL exports do this).
  const std::vector<Vec3> v = {Vec3(-0.05, -0.05, 0), Vec3(0.05, -0.05, 0), Vec3(0.05, 0.05, 0), Vec3(-0.05, 0.05, 0)};
  const TriangleMesh doubled(v, {Tri{0, 1, 2}, Tri{0, 2, 3}, Tri{0, 1, 2}, Tri{0, 2, 3}}, "doubled");
  const TriangleMesh flipped(v, {Tri{0, 1, 2}, Tri{0, 2, 3}, Tri{0, 2, 1}, Tri{0, 3, 2}}, "flipped");
  const double r = 0.002, d = 1e-4;
  for (const TriangleMesh* m : {&doubled, &flipped}) {
    CAPTURE(m == &doubled ? "doubled" : "flipped");
    CHECK(m->triangle_count() == 4);
    for (const Vec3& x : {Vec3(0.0123, -0.021, 0), Vec3(0.01, 0.01, 0), Vec3(0, 0, 0), Vec3(0.05, 0.05, 0),
                          Vec3(0.05, 0.003, 0)}) {
      CAPTURE(x.transpose());
      check_one(*m, x + Vec3(0, 0, r - d), r, Vec3::UnitZ(), d);
      check_one(*m, x - Vec3(0, 0, r - d), r, -Vec3::UnitZ(), d);
    }
  }
  // The centre exactly on the plate: one contact, overlap = radius, normal along either side.
  const TriangleMesh plate(v, {Tri{0, 1, 2}, Tri{0, 2, 3}}, "plate");
  for (const Vec3& x : {Vec3(0.0123, -0.021, 0), Vec3(0.01, 0.01, 0)}) {
    std::vector<MeshContact> out;
    firn::sphere_mesh_contacts(plate, x, r, all_triangles(plate), out);
    INFO("centre (" << x.transpose() << ") on the plate: " << describe(out));
    REQUIRE(out.size() == 1);
    CHECK_THAT(out[0].overlap, WithinAbs(r, 1e-15));
    CHECK_THAT(std::abs(out[0].normal.z()), WithinAbs(1.0, 1e-12));
    CHECK(out[0].normal.allFinite());
  }
}
