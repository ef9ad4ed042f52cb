// Packing inside a closed mesh: the winding number, the enclosed volume, refusing an
// open mesh, and a packing in a meshed ball that meets its density with every sphere
// wholly inside.
#include <firn/packing.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>

using Catch::Matchers::Contains;
using firn::PackingRegion;
using firn::PackingRequest;
using firn::TriangleMesh;
using firn::Vec3;

namespace {

/// A closed latitude-longitude sphere of radius r around c (outward winding).
TriangleMesh ball(const Vec3& c, double r, int rings = 24, int segments = 48) {
  std::vector<Vec3> v{c + Vec3(0, 0, r)};
  for (int i = 1; i < rings; ++i) {
    const double theta = firn::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * firn::pi * j / segments;
      v.push_back(c + r * Vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)));
    }
  }
  v.push_back(c - Vec3(0, 0, r));
  const auto at = [&](int ring, int j) { return static_cast<firn::Index>(1 + (ring - 1) * segments + (j % segments)); };
  std::vector<TriangleMesh::Triangle> t;
  for (int j = 0; j < segments; ++j) t.push_back({0, at(1, j), at(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      t.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  const auto south = static_cast<firn::Index>(v.size() - 1);
  for (int j = 0; j < segments; ++j) t.push_back({south, at(rings - 1, j + 1), at(rings - 1, j)});
  return TriangleMesh(v, t, "ball");
}

/// The unit cube [0, a]^3 as 12 triangles; `open` leaves out the top two.
TriangleMesh cube(double a, bool open = false) {
  std::vector<Vec3> v;
  for (int k = 0; k < 8; ++k) v.emplace_back(a * (k & 1), a * ((k >> 1) & 1), a * ((k >> 2) & 1));
  std::vector<TriangleMesh::Triangle> t = {{0, 2, 1}, {1, 2, 3}, {0, 1, 5}, {0, 5, 4}, {1, 3, 7}, {1, 7, 5},
                                           {3, 2, 6}, {3, 6, 7}, {2, 0, 4}, {2, 4, 6}};
  if (!open) {
    t.push_back({4, 5, 7});
    t.push_back({4, 7, 6});
  }
  return TriangleMesh(v, t, "cube");
}

/// A request for 1 mm spheres in a meshed ball of radius r around c.
PackingRequest ball_request(const Vec3& c, double r, double density, std::uint64_t seed) {
  PackingRequest request;
  request.region = PackingRegion::closed_mesh(ball(c, r));
  request.diameter = 1e-3;
  request.target_density = density;
  request.seed = seed;
  return request;
}

}  // namespace

TEST_CASE("the winding number of a closed mesh is 1 inside and 0 outside", "[packing][mesh]") {
  const TriangleMesh box = cube(1.0);
  CHECK(firn::winding_number(box, Vec3(0.5, 0.5, 0.5)) == Approx(1.0).margin(1e-12));
  CHECK(firn::winding_number(box, Vec3(0.01, 0.99, 0.5)) == Approx(1.0).margin(1e-9));
  CHECK(firn::winding_number(box, Vec3(1.5, 0.5, 0.5)) == Approx(0.0).margin(1e-12));
  CHECK(firn::winding_number(box, Vec3(-3, 7, 2)) == Approx(0.0).margin(1e-12));
}

TEST_CASE("a mesh region encloses the mesh's volume and refuses an open mesh", "[packing][mesh]") {
  const PackingRegion r = PackingRegion::closed_mesh(cube(0.02));
  CHECK(r.volume() == Approx(8e-6).epsilon(1e-12));
  CHECK(r.bottom() == 0.0);
  CHECK(r.top() == Approx(0.02));
  const double a = 0.01;
  // A latitude-longitude ball's volume, exactly: below the sphere's by the facets.
  const PackingRegion b = PackingRegion::closed_mesh(ball(Vec3::Zero(), a));
  CHECK(b.volume() < 4.0 / 3.0 * firn::pi * a * a * a);
  CHECK(b.volume() == Approx(4.0 / 3.0 * firn::pi * a * a * a).epsilon(0.02));
  CHECK(b.contains_sphere(Vec3::Zero(), 0.5 * a));
  CHECK_FALSE(b.contains_sphere(Vec3(0.8 * a, 0, 0), 0.3 * a));  // pokes through the surface
  CHECK_FALSE(b.contains_sphere(Vec3(2 * a, 0, 0), 0.1 * a));    // outside
  REQUIRE_THROWS_WITH(PackingRegion::closed_mesh(cube(0.02, true), "lid.stl"),
                      Contains("region lid.stl: the mesh is not closed: 4 of its") &&
                          Contains("watertight"));
}

TEST_CASE("a packing inside a meshed ball meets its density with every sphere wholly inside", "[packing][mesh]") {
  constexpr double d = 1e-3, a = 8e-3;
  const Vec3 centre(0.001, -0.002, 0.01);
  const PackingRequest request = ball_request(centre, a, 350, 3);
  const firn::PackingResult result = firn::generate_packing(request);
  INFO("deposited " << result.deposited << " at " << result.deposited_density << " kg/m3, kept "
                    << result.centres.size() << ", coordination " << result.coordination_number);
  CHECK(result.achieved_density == Approx(350).epsilon(0.01));
  CHECK(result.centres.size() > 500);
  // Inside the faceted ball: the facets' inradius bounds it from inside.
  const double inner = a * std::cos(firn::pi / 24) * std::cos(firn::pi / 48);
  double farthest = 0;
  for (const Vec3& x : result.centres) farthest = std::max(farthest, (x - centre).norm());
  CHECK(farthest + 0.5 * d <= a * (1 + 1e-9));
  CHECK(farthest + 0.5 * d > inner - d);  // filled out to the surface
  // The cut keeps the bulk's density (about 535 kg/m3) but for a shell of about half a
  // diameter at the surface, where spheres were cut rather than packed against it.
  const double shell = std::pow((a - 0.5 * d) / a, 3);
  CHECK(result.deposited_density == Approx(535 * shell).epsilon(0.08));
  const firn::PackingResult again = firn::generate_packing(request);
  CHECK(again.centres == result.centres);
}

TEST_CASE("settling in a meshed ball packs denser than deposition, wholly inside and without overlap",
          "[packing][mesh]") {
  // A mesh region is settled as its bounding box and cut to the surface (docs/model.md).
  constexpr double d = 1e-3, a = 5e-3;
  const Vec3 centre(0.002, 0.001, -0.004);
  PackingRequest request = ball_request(centre, a, 350, 2);
  const firn::PackingResult deposited = firn::generate_packing(request);
  // 400 kg/m3 is beyond the deposition here (walls all around: 377 kg/m3).
  request.target_density = 400;
  REQUIRE_THROWS_WITH(firn::generate_packing(request), Contains("settle the packing"));
  request.method = firn::PackingMethod::settling;
  const firn::PackingResult settled = firn::generate_packing(request);
  INFO("deposited " << deposited.deposited << " at " << deposited.deposited_density << " kg/m3; settled "
                    << settled.deposited << " at " << settled.deposited_density << ", kept "
                    << settled.centres.size());
  CHECK(settled.achieved_density == Approx(400).epsilon(0.01));
  CHECK(settled.deposited_density > deposited.deposited_density + 20);
  for (const Vec3& x : settled.centres) CHECK((x - centre).norm() + 0.5 * d <= a * (1 + 1e-9));
  double closest2 = 1e300;
  for (std::size_t i = 0; i < settled.centres.size(); ++i)
    for (std::size_t j = i + 1; j < settled.centres.size(); ++j)
      closest2 = std::min(closest2, (settled.centres[i] - settled.centres[j]).squaredNorm());
  CHECK(std::sqrt(closest2) >= d * (1 - 1e-9));
  CHECK(firn::generate_packing(request).centres == settled.centres);
}
