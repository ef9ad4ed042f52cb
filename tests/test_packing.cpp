// The packing generator: ballistic deposition, connectivity-preserving removal to a
// target density, determinism, the limits it refuses, and the CSV reader.
#include <firn/packing.hpp>

#include <catch2/catch.hpp>

#include "size_statistics.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>

using Catch::Matchers::Contains;
using firn::PackingRegion;
using firn::PackingRequest;
using firn::Vec3;

namespace {

constexpr double d = 1e-3;  // the paper's 1 mm grains
constexpr double ice = 917.0;

PackingRegion cube(double edge_in_d) { return PackingRegion::box(Vec3::Zero(), Vec3::Constant(edge_in_d * d)); }
PackingRegion upright_cylinder(double diameter_in_d, double height_in_d) {
  return PackingRegion::cylinder(Vec3(0.01, -0.02, 0.005), diameter_in_d * d / 2, height_in_d * d);
}

PackingRequest request(const PackingRegion& region, double density, std::uint64_t seed = 1) {
  PackingRequest r;
  r.region = region;
  r.diameter = d;
  r.target_density = density;
  r.particle_density = ice;
  r.seed = seed;
  return r;
}

double sphere_volume() { return firn::pi * d * d * d / 6.0; }

/// The closest pair distance, brute force.
double closest_distance(const std::vector<Vec3>& x) {
  double closest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) closest = std::min(closest, (x[i] - x[j]).squaredNorm());
  return std::sqrt(closest);
}

/// Breadth-first search over the pairs closer than `distance` (found brute force).
bool connected(const std::vector<Vec3>& x, double distance) {
  if (x.empty()) return true;
  std::vector<char> seen(x.size(), 0);
  std::vector<std::size_t> queue{0};
  seen[0] = 1;
  for (std::size_t head = 0; head < queue.size(); ++head)
    for (std::size_t j = 0; j < x.size(); ++j)
      if (!seen[j] && (x[queue[head]] - x[j]).norm() < distance) seen[j] = 1, queue.push_back(j);
  return queue.size() == x.size();
}

/// Solid fraction from the centres inside an inner box (an unbiased estimate away from walls).
double bulk_solid_fraction(const std::vector<Vec3>& x, const Vec3& lo, const Vec3& hi) {
  std::size_t n = 0;
  for (const Vec3& p : x) n += (p.array() >= lo.array()).all() && (p.array() < hi.array()).all();
  return static_cast<double>(n) * sphere_volume() / (hi - lo).prod();
}

std::string error_of(const PackingRequest& r) {
  try {
    firn::generate_packing(r);
  } catch (const firn::Error& e) {
    return e.what();
  }
  FAIL("generate_packing did not throw");
  return "";
}

struct TempFile {
  std::filesystem::path path;
  explicit TempFile(const std::string& content) {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() / ("firn_packing_" + std::to_string(rd()) + ".csv");
    std::ofstream(path) << content;
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

}  // namespace

TEST_CASE("deposition gives a random dense packing inside the region", "[packing]") {
  const PackingRegion region = cube(16);
  const auto x = firn::deposit_spheres(region, d, 7);
  REQUIRE(x.size() > 1000);
  const double whole = static_cast<double>(x.size()) * sphere_volume() / region.volume();
  // Away from the walls (2 d from every face) drop and roll packs at about 0.58
  // (Visscher & Bolsterli: 0.582); walls and the cut top lower the region's mean.
  const double bulk = bulk_solid_fraction(x, Vec3::Constant(2 * d), Vec3::Constant(14 * d));
  WARN("deposition in a 16 d cube: " << x.size() << " spheres, solid fraction " << whole << " in the region, "
                                     << bulk << " in the bulk");
  CHECK(bulk > 0.55);
  CHECK(bulk < 0.62);
  CHECK(whole > 0.50);
  CHECK(whole < bulk);
  CHECK(closest_distance(x) >= d * (1 - 1e-9));
  for (const Vec3& p : x) REQUIRE(region.contains_sphere(p, d / 2, 1e-9 * d));
  // Full to the top: the highest sphere is within a diameter of it.
  double highest = 0;
  for (const Vec3& p : x) highest = std::max(highest, p.z());
  CHECK(highest > region.top() - 1.5 * d);

  SECTION("a cylinder, its wall a fine polygon inside the true one") {
    const PackingRegion c = upright_cylinder(16, 12);
    const auto y = firn::deposit_spheres(c, d, 7);
    const double cylinder_bulk = bulk_solid_fraction(y, c.base + Vec3(-4 * d, -4 * d, 2 * d), c.base + Vec3(4 * d, 4 * d, 10 * d));
    WARN("deposition in a cylinder 16 d wide, 12 d high: " << y.size() << " spheres, solid fraction "
                                                         << y.size() * sphere_volume() / c.volume() << " in the region, "
                                                         << cylinder_bulk << " in the bulk");
    CHECK(cylinder_bulk > 0.55);
    CHECK(cylinder_bulk < 0.62);
    CHECK(closest_distance(y) >= d * (1 - 1e-9));
    for (const Vec3& p : y) REQUIRE(c.contains_sphere(p, d / 2, 1e-9 * d));
  }
}

TEST_CASE("packings reach the target density within 1%, connected, without overlap", "[packing]") {
  struct Case {
    const char* name;
    PackingRegion region;
    double density;
  };
  // 500 kg/m3 (solid fraction 0.545) needs a larger region: walls lower the deposited density.
  const std::vector<Case> cases{{"box 300", cube(12), 300},
                                {"box 400", cube(12), 400},
                                {"box 500", cube(24), 500},
                                {"cylinder 300", upright_cylinder(14, 12), 300},
                                {"cylinder 400", upright_cylinder(14, 12), 400},
                                {"cylinder 500", upright_cylinder(24, 24), 500}};
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const auto r = firn::generate_packing(request(c.region, c.density));
      INFO(c.name << ": " << r.centres.size() << " particles, density " << r.achieved_density << ", deposited "
                  << r.deposited_density << ", coordination " << r.coordination_number);
      CHECK(r.achieved_density == Approx(c.density).epsilon(0.01));
      CHECK(r.achieved_density ==
            Approx(static_cast<double>(r.centres.size()) * ice * sphere_volume() / c.region.volume()));
      CHECK(r.solid_fraction == Approx(r.achieved_density / ice));
      CHECK(r.deposited == r.centres.size() + r.removed);
      CHECK(r.deposited_density > r.achieved_density * 0.99);
      CHECK(r.radius == d / 2);
      CHECK(r.coordination_number > 2.0);
      CHECK(r.coordination_number < 12.0);
      if (r.centres.size() < 5000) {
        CHECK(closest_distance(r.centres) >= d * (1 - 1e-9));
        CHECK(connected(r.centres, 1.1 * d));
      } else {  // the pairs are checked against brute force below
        CHECK(firn::pairs_within(r.centres, d * (1 - 2e-9)).empty());
        const auto pairs = firn::pairs_within(r.centres, 1.1 * d);
        CHECK(static_cast<double>(2 * pairs.size()) / static_cast<double>(r.centres.size()) ==
              Approx(r.coordination_number));
      }
      for (const Vec3& p : r.centres) REQUIRE(c.region.contains_sphere(p, d / 2, 1e-9 * d));
    }
  }
}

TEST_CASE("packing: the coordination number falls with density, the bond distance widens the graph", "[packing]") {
  const auto dense = firn::generate_packing(request(cube(12), 450));
  const auto loose = firn::generate_packing(request(cube(12), 250));
  CHECK(loose.coordination_number < dense.coordination_number);
  CHECK(connected(loose.centres, 1.1 * d));
  PackingRequest wide = request(cube(12), 250);
  wide.bond_distance = 1.3;
  const auto w = firn::generate_packing(wide);
  CHECK(connected(w.centres, 1.3 * d));
  CHECK(w.coordination_number > loose.coordination_number);
}

TEST_CASE("packing is deterministic for a seed", "[packing]") {
  const auto a = firn::generate_packing(request(upright_cylinder(12, 10), 350, 42));
  const auto b = firn::generate_packing(request(upright_cylinder(12, 10), 350, 42));
  const auto c = firn::generate_packing(request(upright_cylinder(12, 10), 350, 43));
  REQUIRE(a.centres.size() == b.centres.size());
  bool identical = true;
  for (std::size_t i = 0; i < a.centres.size(); ++i) identical = identical && a.centres[i] == b.centres[i];
  CHECK(identical);  // bit for bit
  CHECK(a.coordination_number == b.coordination_number);
  bool differs = a.centres.size() != c.centres.size();
  for (std::size_t i = 0; !differs && i < a.centres.size(); ++i) differs = a.centres[i] != c.centres[i];
  CHECK(differs);
}

TEST_CASE("impossible packings are refused with the limit in the message", "[packing]") {
  SECTION("above what the deposition reached") {
    const std::string message = error_of(request(cube(10), 600));
    CHECK_THAT(message, Contains("target 600 kg/m3 is above the"));
    CHECK_THAT(message, Contains("kg/m3 the deposition reached in this region"));
    // Denser than the deposition in this small region, though not than ice.
    CHECK_THAT(error_of(request(cube(10), 520)), Contains("target 520 kg/m3 is above the"));
  }
  SECTION("below the lowest reachable density") {
    // One 1 mm ice sphere in a 5 mm cube is 3.84 kg/m3.
    const std::string message = error_of(request(cube(5), 1));
    CHECK_THAT(message, Contains("target 1 kg/m3 is below the lowest density reachable in this region, 3.841 kg/m3"));
    CHECK_THAT(error_of(request(cube(5), 10)), Contains("cannot be met within 1%"));
    CHECK_THAT(error_of(request(cube(5), 10)), Contains("2 particles give 7.682 kg/m3, 3 give 11.52 kg/m3"));
  }
  SECTION("a region too small for one particle") {
    CHECK_THAT(error_of(request(PackingRegion::box(Vec3::Zero(), Vec3(0.5e-3, 2e-3, 2e-3)), 300)),
               Contains("too small for one particle of diameter 0.001 m"));
    CHECK_THAT(error_of(request(upright_cylinder(0.8, 5), 300)), Contains("too small for one particle"));
  }
  SECTION("non-positive sizes") {
    PackingRequest r = request(cube(8), 300);
    r.diameter = 0;
    CHECK_THAT(error_of(r), Contains("diameter must be > 0"));
    r = request(cube(8), -5);
    CHECK_THAT(error_of(r), Contains("target density must be > 0"));
    r = request(cube(8), 300);
    r.particle_density = 0;
    CHECK_THAT(error_of(r), Contains("particle density must be > 0"));
    r = request(cube(8), 300);
    r.bond_distance = 0.9;
    CHECK_THAT(error_of(r), Contains("bond distance must be >= 1"));
    CHECK_THAT(error_of(request(PackingRegion::box(Vec3::Zero(), Vec3(1e-2, -1e-2, 1e-2)), 300)),
               Contains("must be greater than min"));
    CHECK_THAT(error_of(request(PackingRegion::cylinder(Vec3::Zero(), 0, 1e-2), 300)),
               Contains("cylinder radius must be > 0"));
    CHECK_THAT(error_of(request(PackingRegion::cylinder(Vec3::Zero(), 1e-2, 0), 300)),
               Contains("cylinder height must be > 0"));
  }
  SECTION("a unit mistake") {
    PackingRequest r = request(cube(8), 300);
    r.diameter = 1e-6;
    CHECK_THAT(error_of(r), Contains("check the units"));
  }
}

TEST_CASE("settling packs denser than deposition, inside the region and without overlap", "[packing]") {
  const PackingRegion region = GENERATE(cube(10), upright_cylinder(12, 8));
  const auto settled = firn::settle_spheres(region, d, 4);
  const auto deposited = firn::deposit_spheres(region, d, 4);
  const double fraction = static_cast<double>(settled.size()) * sphere_volume() / region.volume();
  const double deposited_fraction = static_cast<double>(deposited.size()) * sphere_volume() / region.volume();
  INFO("settled " << settled.size() << " spheres, solid fraction " << fraction << "; deposited "
                  << deposited.size() << ", " << deposited_fraction);
  // Measured: 0.58 and 0.51 (cube), 0.57 and 0.50 (cylinder): walls lower both.
  CHECK(fraction > deposited_fraction + 0.05);
  CHECK(fraction > 0.55);
  CHECK(fraction < 0.64);  // a random close packing, not a crystal
  CHECK(closest_distance(settled) >= d * (1 - 1e-9));
  for (const Vec3& x : settled) CHECK(region.contains_sphere(x, d / 2, 1e-9 * d));
  for (std::size_t i = 1; i < settled.size(); ++i) CHECK(settled[i - 1].z() <= settled[i].z());
  if (region.kind == PackingRegion::Kind::box) {  // once: each settling takes a second or two
    CHECK(firn::settle_spheres(region, d, 4) == settled);
    CHECK(firn::settle_spheres(region, d, 5) != settled);
  }
}

TEST_CASE("a settled packing reaches densities above the deposition's", "[packing]") {
  // A 10 d cube: deposition reaches 465 kg/m3, settling 523-533 (by the seed).
  PackingRequest r = request(cube(10), 510, 2);
  CHECK_THAT(error_of(r), Contains("settle the packing (method = \"settling\", denser)"));
  r.method = firn::PackingMethod::settling;
  const auto packing = firn::generate_packing(r);
  CHECK(packing.achieved_density == Approx(510).epsilon(0.01));
  CHECK(packing.deposited_density > 510);
  CHECK(packing.removed > 0);
  CHECK(connected(packing.centres, 1.1 * d * (1 + 1e-9)));
  CHECK(closest_distance(packing.centres) >= d * (1 - 1e-9));
  r.target_density = 600;
  const std::string message = error_of(r);
  CHECK_THAT(message, Contains("kg/m3 the settling reached in this region"));
  CHECK_THAT(message, !Contains("method = "));
}

TEST_CASE("a packing of 10,000 particles", "[packing]") {
  // 10,000 particles of 1 mm at 400 kg/m3 fill 12,003 mm^3.
  const PackingRegion region = PackingRegion::box(Vec3::Zero(), Vec3(23e-3, 23e-3, 22.69e-3));
  const auto start = std::chrono::steady_clock::now();
  const auto r = firn::generate_packing(request(region, 400, 5));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WARN("10,000-particle packing: " << r.centres.size() << " particles (" << r.deposited << " deposited, solid fraction "
                                   << r.deposited_solid_fraction << "; " << r.removed << " removed), density "
                                   << r.achieved_density << " kg/m3, coordination " << r.coordination_number << ", in "
                                   << seconds << " s");
  CHECK(r.centres.size() == Approx(10000).epsilon(0.01));
  CHECK(r.achieved_density == Approx(400).epsilon(0.01));
  CHECK(firn::pairs_within(r.centres, d * (1 - 2e-9)).empty());
}

TEST_CASE("pairs_within agrees with brute force", "[packing]") {
  // 400 points: sparse cells (the sorted-key search); 3,000: the dense grid.
  const std::size_t count = GENERATE(400, 3000);
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> u(-2.0, 3.0);
  std::vector<Vec3> x(count);
  for (auto& p : x) p = Vec3(u(random), u(random), u(random));
  x.push_back(x[5] + Vec3(0.4, 0, 0));  // exactly at the distance
  const auto last = static_cast<firn::Index>(x.size() - 1);
  const auto pairs = firn::pairs_within(x, 0.4);
  std::vector<std::pair<firn::Index, firn::Index>> expected;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j)
      if ((x[i] - x[j]).norm() < 0.4 * (1 + 1e-9))
        expected.emplace_back(static_cast<firn::Index>(i), static_cast<firn::Index>(j));
  CHECK(pairs == expected);
  CHECK(std::find(pairs.begin(), pairs.end(), std::pair<firn::Index, firn::Index>(5, last)) != pairs.end());
}

TEST_CASE("read_packing_csv reads x, y, z, radius and names file and line on errors", "[packing]") {
  SECTION("a good file, columns in any order, comments and blank lines") {
    TempFile f("# from a tomography\nid, radius, x, y, z\n1, 0.5e-3, 0, 0, 0.5e-3\n\n2, 0.6e-3, 1.1e-3, 0, 0.6e-3\r\n");
    const auto p = firn::read_packing_csv(f.path);
    REQUIRE(p.centres.size() == 2);
    CHECK(p.centres[1] == Vec3(1.1e-3, 0, 0.6e-3));
    CHECK(p.radii == std::vector<double>{0.5e-3, 0.6e-3});
  }
  SECTION("errors") {
    TempFile no_radius("x,y,z\n0,0,0\n");
    CHECK_THAT([&] {
      try {
        firn::read_packing_csv(no_radius.path);
      } catch (const firn::Error& e) {
        return std::string(e.what());
      }
      return std::string();
    }(), Contains(no_radius.path.string() + ":1: the header must name the columns x, y, z and radius"));
    const auto message = [](const std::string& content) {
      TempFile f(content);
      try {
        firn::read_packing_csv(f.path);
      } catch (const firn::Error& e) {
        return std::string(e.what()).substr(f.path.string().size());
      }
      return std::string("no error");
    };
    CHECK_THAT(message("x,y,z,radius\n0,0,0,1e-3\n0,0,abc,1e-3\n"), Contains(":3: column 3 is not a finite number: 'abc'"));
    CHECK_THAT(message("x,y,z,radius\n0,0,0\n"), Contains(":2: expected 4 comma-separated values"));
    CHECK_THAT(message("x,y,z,radius\n0,0,0,-1\n"), Contains(":2: radius must be > 0"));
    CHECK_THAT(message("x,y,z,radius\n"), Contains("no spheres after the header"));
  }
  SECTION("a missing file") {
    try {
      firn::read_packing_csv("/no/such/packing.csv");
      FAIL("no error");
    } catch (const firn::Error& e) {
      CHECK_THAT(e.what(), Contains("'/no/such/packing.csv': cannot open it"));
    }
  }
}

TEST_CASE("pairs_reaching agrees with brute force for spheres of several sizes", "[packing][sizes]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> x(1500);
  std::vector<double> r(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = Vec3(u(rng), u(rng), u(rng)) * 0.02;
    r[i] = i % 10 == 0 ? 1e-3 : (i % 3 == 0 ? 0.25e-3 : 0.1e-3);  // 1:10 and 1:4
  }
  const double factor = 1.1, extra = 2e-5;
  std::vector<std::pair<firn::Index, firn::Index>> brute;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      const double reach = factor * (r[i] + r[j]) + extra;
      if ((x[i] - x[j]).squaredNorm() < reach * reach) brute.emplace_back(firn::Index(i), firn::Index(j));
    }
  CHECK(firn::pairs_reaching(x, r, factor, extra) == brute);
  REQUIRE(!brute.empty());
}

namespace {
// A settled packing of several sizes in a box 10 x 10 x 6 mm.
firn::PackingResult sized_packing(const firn::SizeDistribution& sizes, double density, std::uint64_t seed) {
  PackingRequest q;
  q.region = PackingRegion::box(Vec3::Zero(), Vec3(0.01, 0.01, 0.006));
  q.method = firn::PackingMethod::settling;
  q.sizes = sizes;
  q.target_density = density;
  q.particle_density = 917;
  q.seed = seed;
  return firn::generate_packing(q);
}
}  // namespace

TEST_CASE("packings of several sizes: the sizes asked for, the density within 1%, no overlap", "[packing][sizes]") {
  SECTION("two sizes, half the mass each (1:2)") {
    firn::SizeDistribution sizes;
    sizes.kind = firn::SizeDistribution::Kind::fractions;
    sizes.fractions = {{1e-3, 0.5}, {0.5e-3, 0.5}};
    const auto r = sized_packing(sizes, 450, 1);
    REQUIRE(r.radii.size() == r.centres.size());
    CHECK(r.achieved_density == Approx(450).epsilon(0.01));
    double small_mass = 0, mass = 0;
    for (double radius : r.radii) {
      REQUIRE((radius == 0.5e-3 || radius == 0.25e-3));
      mass += radius * radius * radius;
      if (radius < 0.4e-3) small_mass += radius * radius * radius;
    }
    INFO(r.centres.size() << " spheres, small spheres' mass share " << small_mass / mass);
    // The walls keep the large spheres' centres farther from them, so a small box holds a little
    // more of the small ones than the mix asks for.
    CHECK(small_mass / mass == Approx(0.5).margin(0.05));
    CHECK(firn::pairs_closer_than(r.centres, r.radii, 1.0 - 1e-9).empty());  // no overlap
    for (std::size_t i = 0; i < r.centres.size(); ++i)
      REQUIRE(PackingRegion::box(Vec3::Zero(), Vec3(0.01, 0.01, 0.006)).contains_sphere(r.centres[i], r.radii[i], 1e-12));
    // Deterministic for a seed, and another seed gives another packing.
    const auto again = sized_packing(sizes, 450, 1);
    CHECK(again.centres == r.centres);
    CHECK(again.radii == r.radii);
    CHECK(sized_packing(sizes, 450, 2).centres != r.centres);
  }
  SECTION("a cut lognormal: the packed diameters pass a Kolmogorov-Smirnov test at 1 %") {
    firn::SizeDistribution sizes;
    sizes.kind = firn::SizeDistribution::Kind::lognormal;
    sizes.median = 0.6e-3;
    sizes.sigma = 0.25;
    sizes.min = 0.4e-3;
    sizes.max = 1e-3;
    const auto r = sized_packing(sizes, 450, 3);
    CHECK(r.achieved_density == Approx(450).epsilon(0.01));
    std::vector<double> d;
    for (double radius : r.radii) d.push_back(2 * radius);
    std::sort(d.begin(), d.end());
    CHECK(d.front() >= sizes.min);
    CHECK(d.back() <= sizes.max);
    const double ks = firn_test::lognormal_ks_statistic(d, sizes);
    INFO(d.size() << " spheres, KS statistic " << ks);
    CHECK(ks < 1.63 / std::sqrt(static_cast<double>(d.size())));
    CHECK(firn::pairs_closer_than(r.centres, r.radii, 1.0 - 1e-9).empty());
  }
  SECTION("the deposition takes one size") {
    firn::SizeDistribution sizes;
    sizes.kind = firn::SizeDistribution::Kind::fractions;
    sizes.fractions = {{1e-3, 0.5}, {0.5e-3, 0.5}};
    PackingRequest q;
    q.region = PackingRegion::box(Vec3::Zero(), Vec3::Constant(0.008));
    q.sizes = sizes;
    q.target_density = 400;
    CHECK_THROWS_WITH(firn::generate_packing(q), Contains("give method = \"settling\""));
  }
}
