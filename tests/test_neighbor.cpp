// Neighbour list: the cell-grid Verlet list against an independent brute-force
// reference, on dense, sparse, flat and polydisperse clouds, after moves and after a
// re-sort for locality; the rebuild criterion (half the skin).
#include "physics_helpers.hpp"

#include <firn/neighbor.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#ifdef _OPENMP
#include <omp.h>
#endif

using firn::Index;
using firn::NeighborList;
using firn::ParticleStore;
using firn::Vec3;

namespace {

using Pairs = std::vector<std::pair<Index, Index>>;

/// The reference, written independently of the solver: all i < j with |xi - xj| < ri + rj + skin.
Pairs reference_pairs(const ParticleStore& p, double skin) {
  Pairs out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double reach = p.radius[i] + p.radius[j] + skin;
      if ((p.position[i] - p.position[j]).squaredNorm() < reach * reach)
        out.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
    }
  return out;
}

Pairs listed(const NeighborList& nl) {
  Pairs out;
  for (std::size_t k = 0; k < nl.first.size(); ++k) out.emplace_back(nl.first[k], nl.second[k]);
  return out;
}

/// Pairs as sets of stable particle ids, independent of the storage order.
std::set<std::pair<std::int64_t, std::int64_t>> id_pairs(const ParticleStore& p, const Pairs& pairs) {
  std::set<std::pair<std::int64_t, std::int64_t>> s;
  for (auto [i, j] : pairs) {
    auto a = p.id[static_cast<std::size_t>(i)], b = p.id[static_cast<std::size_t>(j)];
    if (a > b) std::swap(a, b);
    s.emplace(a, b);
  }
  return s;
}

/// The list equals the reference as a set, and has the documented form: i < j, sorted, no repeats.
void check_list(const NeighborList& nl, const ParticleStore& p, std::size_t min_pairs) {
  REQUIRE(nl.first.size() == nl.second.size());
  const Pairs got = listed(nl);
  for (auto [i, j] : got) REQUIRE(i < j);
  REQUIRE(std::is_sorted(got.begin(), got.end()));
  REQUIRE(std::adjacent_find(got.begin(), got.end()) == got.end());
  const Pairs want = reference_pairs(p, nl.skin);
  CHECK(want.size() >= min_pairs);  // the case really has contacts to find
  CHECK(got.size() == want.size());
  CHECK(got == want);  // both sorted: equal as sets
  // The solver's own brute force (used elsewhere as a reference) agrees too.
  auto bf = NeighborList::brute_force(p, nl.skin);
  std::sort(bf.begin(), bf.end());
  CHECK(bf == want);
}

ParticleStore uniform_cloud(std::size_t n, const Vec3& lo, const Vec3& hi, double rmin, double rmax, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ParticleStore p;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 x;
    for (int a = 0; a < 3; ++a) x[a] = lo[a] + (hi[a] - lo[a]) * u(rng);
    p.add(x, rmin + (rmax - rmin) * u(rng), 917.0, 0);
  }
  return p;
}

void jiggle(ParticleStore& p, double amplitude, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& x : p.position) x += amplitude * Vec3(u(rng), u(rng), u(rng));
}

}  // namespace

TEST_CASE("neighbour list equals brute force on uniform random clouds", "[neighbor]") {
  const double skin = 0.2e-3;
  // Sizes and box edges chosen for a few neighbours per particle (with overlaps: no physics here).
  const std::vector<std::pair<std::size_t, double>> cases = {{300, 6e-3}, {1000, 9e-3}, {2000, 11e-3}};
  for (auto [n, edge] : cases) {
    DYNAMIC_SECTION("n = " << n) {
      ParticleStore p = uniform_cloud(n, Vec3::Zero(), Vec3::Constant(edge), 0.3e-3, 1e-3, static_cast<unsigned>(n));
      NeighborList nl;
      nl.skin = skin;
      nl.build(p);
      check_list(nl, p, n);  // at least about one pair per particle
      CHECK(nl.builds() == 1);
    }
  }
}

TEST_CASE("neighbour list equals brute force on a very sparse cloud, with clusters and an outlier", "[neighbor]") {
  // 500 spheres of 1 mm in a 1 m cube: almost no pairs, a grid far too fine to hold
  // all cells (the list must coarsen it), plus tight clusters and one particle 1 km away.
  ParticleStore p = uniform_cloud(500, Vec3::Zero(), Vec3::Constant(1.0), 0.5e-3, 1e-3, 7);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int c = 0; c < 20; ++c) {
    const Vec3 centre(0.05 * c, 0.5 + 0.02 * c, 0.9 - 0.04 * c);
    for (int k = 0; k < 6; ++k) p.add(centre + 1.5e-3 * Vec3(u(rng), u(rng), u(rng)), 0.7e-3, 917.0, 0);
  }
  p.add(Vec3(1000.0, -1000.0, 1000.0), 1e-3, 917.0, 0);
  p.add(Vec3(1000.0, -1000.0, 1000.0015), 1e-3, 917.0, 0);  // a pair far from everything else
  NeighborList nl;
  nl.skin = 0.3e-3;
  nl.build(p);
  check_list(nl, p, 100);
}

TEST_CASE("neighbour list equals brute force where many cells share a bucket, across the origin", "[neighbor]") {
  // 60 touching spheres along a diagonal through the origin span about 90 cells of the hashed
  // grid, which has 128 buckets for 60 particles: cells share buckets, and a particle's 27
  // neighbour cells can list one bucket twice (the list must hold each pair once). A cluster
  // 1e9 m away and one beyond 1e15 cells (every coordinate there falls in one cell) join them.
  ParticleStore p;
  for (int k = -30; k < 30; ++k) p.add(Vec3(1.0, 1.0, 1.0) * (0.55e-3 * k), 0.5e-3, 917.0, 0);  // 0.95 mm apart
  for (int k = 0; k < 4; ++k) p.add(Vec3(1e9, -1e9 + 0.8e-3 * k, 0.0), 0.5e-3, 917.0, 0);
  p.add(Vec3(1e20, 0.0, 0.0), 0.5e-3, 917.0, 0);
  p.add(Vec3(1e20, 0.0, 0.0) * 1.0000001, 0.5e-3, 917.0, 0);  // far apart, in the same last cell
  NeighborList nl;
  nl.skin = 0.1e-3;
  nl.build(p);
  check_list(nl, p, 59 + 3);
}

TEST_CASE("neighbour list equals brute force on a flat layer and on a line", "[neighbor]") {
  const double skin = 0.1e-3;
  SECTION("flat layer: every z exactly equal, the grid is one cell thick") {
    ParticleStore p;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 1500; ++i) p.add(Vec3(0.04 * u(rng), 0.04 * u(rng), 0.25), 0.3e-3 + 0.4e-3 * u(rng), 917.0, 0);
    NeighborList nl;
    nl.skin = skin;
    nl.build(p);
    check_list(nl, p, 300);
  }
  SECTION("line along y: two degenerate axes") {
    ParticleStore p;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 400; ++i) p.add(Vec3(-1.0, 0.2 * u(rng), 3.0), 0.2e-3 + 0.3e-3 * u(rng), 917.0, 0);
    NeighborList nl;
    nl.skin = skin;
    nl.build(p);
    check_list(nl, p, 100);
  }
  SECTION("strongly polydisperse: one sphere 20 x larger than the rest") {
    ParticleStore p = uniform_cloud(800, Vec3::Zero(), Vec3::Constant(0.02), 0.2e-3, 0.5e-3, 9);
    p.add(Vec3::Constant(0.01), 5e-3, 917.0, 0);
    NeighborList nl;
    nl.skin = skin;
    nl.build(p);
    check_list(nl, p, 50);
    // The big sphere (last index) sees everything within 5 mm + r + skin of its centre.
    const Index big = static_cast<Index>(p.size() - 1);
    std::size_t with_big = 0;
    for (std::size_t k = 0; k < nl.first.size(); ++k) with_big += nl.second[k] == big;
    CHECK(with_big > 20);
  }
}

TEST_CASE("neighbour list stays exact after particles move and the list is rebuilt", "[neighbor]") {
  ParticleStore p = uniform_cloud(1200, Vec3::Zero(), Vec3::Constant(9e-3), 0.3e-3, 0.8e-3, 21);
  NeighborList nl;
  nl.skin = 0.15e-3;
  nl.build(p);
  check_list(nl, p, 600);
  const auto before = id_pairs(p, listed(nl));
  // Moves from a fraction of the skin to many particle diameters, and a drift of the
  // whole cloud (the grid follows the bounding box).
  for (const double amplitude : {0.05e-3, 0.5e-3, 3e-3}) {
    jiggle(p, amplitude, static_cast<unsigned>(amplitude * 1e7));
    for (auto& x : p.position) x += Vec3(0.013, -0.2, 7.0);
    nl.build(p);
    check_list(nl, p, 300);
  }
  CHECK(nl.builds() == 4);
  CHECK(id_pairs(p, listed(nl)) != before);  // the moves really changed the neighbourhoods
}

TEST_CASE("neighbour list stays exact after a re-sort for locality", "[neighbor]") {
  ParticleStore p = uniform_cloud(2000, Vec3::Zero(), Vec3::Constant(11e-3), 0.3e-3, 1e-3, 33);
  for (std::size_t i = 0; i < p.size(); ++i) p.velocity[i] = Vec3(static_cast<double>(i), 0, 0);  // a tag to follow
  NeighborList nl;
  nl.skin = 0.2e-3;
  nl.build(p);
  const auto before = id_pairs(p, listed(nl));
  const double rmax = *std::max_element(p.radius.begin(), p.radius.end());

  const std::vector<Index> order = NeighborList::locality_order(p, 2 * rmax + nl.skin);
  REQUIRE(order.size() == p.size());
  std::vector<Index> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<Index> identity(p.size());
  std::iota(identity.begin(), identity.end(), 0);
  REQUIRE(sorted == identity);  // a permutation

  auto mean_step = [](const ParticleStore& q) {
    double s = 0;
    for (std::size_t i = 1; i < q.size(); ++i) s += (q.position[i] - q.position[i - 1]).norm();
    return s / static_cast<double>(q.size() - 1);
  };
  const double step_before = mean_step(p);
  const ParticleStore old = p;
  p.permute(order);
  // Every array moved together: new k holds old order[k].
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto o = static_cast<std::size_t>(order[k]);
    REQUIRE(p.position[k] == old.position[o]);
    REQUIRE(p.radius[k] == old.radius[o]);
    REQUIRE(p.id[k] == old.id[o]);
    REQUIRE(p.velocity[k].x() == static_cast<double>(old.id[o]));
    REQUIRE(p.mass[k] == old.mass[o]);
  }
  // Locality: consecutive particles are much closer in the new order than in random order.
  const double step_after = mean_step(p);
  INFO("mean distance between consecutive particles: random " << step_before << " m, sorted " << step_after << " m");
  CHECK(step_after < 0.3 * step_before);

  nl.build(p);
  check_list(nl, p, 1000);
  CHECK(id_pairs(p, listed(nl)) == before);  // same physical pairs, new indices
}

TEST_CASE("the locality order runs in slabs across the longest side", "[neighbor]") {
  // A flat packing, 20 x 12 x 5 mm: threads' shares should meet at planes across x, the longest side.
  ParticleStore p = uniform_cloud(3000, Vec3::Zero(), Vec3(20e-3, 12e-3, 5e-3), 0.2e-3, 0.3e-3, 55);
  const double slab = 1e-3;
  const std::vector<Index> order = NeighborList::locality_order(p, slab);
  double lowest = 1.0;
  for (const Vec3& x : p.position) lowest = std::min(lowest, x.x());
  const auto slab_of = [&](std::size_t k) {
    return static_cast<long>((p.position[static_cast<std::size_t>(order[k])].x() - lowest) / slab);
  };
  long slabs = 1;
  for (std::size_t k = 1; k < order.size(); ++k) {
    REQUIRE(slab_of(k) >= slab_of(k - 1));  // slab after slab along x
    slabs += slab_of(k) != slab_of(k - 1);
  }
  CHECK(slabs == 20);
  // So any split of the order, a thread's share, is a plane across x give or take one slab.
  for (const std::size_t split : {order.size() / 3, order.size() / 2}) {
    double before = -1.0, after = 1.0;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const double x = p.position[static_cast<std::size_t>(order[k])].x();
      if (k < split) before = std::max(before, x); else after = std::min(after, x);
    }
    CHECK(before - after < slab);
  }
  // Within a slab, recursive bisection: its first half lies on one side of its median in y.
  std::vector<Index> first_slab;
  for (std::size_t k = 0; k < order.size() && slab_of(k) == 0; ++k) first_slab.push_back(order[k]);
  REQUIRE(first_slab.size() > 64);
  const std::size_t half = first_slab.size() / 2;
  double first_max = -1.0, second_min = 1.0;
  for (std::size_t k = 0; k < first_slab.size(); ++k) {
    const double y = p.position[static_cast<std::size_t>(first_slab[k])].y();  // 12 mm: the slab's longest side
    if (k < half) first_max = std::max(first_max, y); else second_min = std::min(second_min, y);
  }
  CHECK(first_max <= second_min);
  // Positions alone decide: a second call gives the same order.
  CHECK(NeighborList::locality_order(p, slab) == order);
}

TEST_CASE("neighbour list does not depend on the thread count", "[neighbor]") {
#ifdef _OPENMP
  const int saved = omp_get_max_threads();
  ParticleStore p = uniform_cloud(2000, Vec3::Zero(), Vec3::Constant(11e-3), 0.3e-3, 1e-3, 44);
  NeighborList one, two;
  one.skin = two.skin = 0.2e-3;
  omp_set_num_threads(1);
  one.build(p);
  omp_set_num_threads(2);
  two.build(p);
  omp_set_num_threads(saved);
  CHECK(one.first == two.first);  // same order too, not just the same set
  CHECK(one.second == two.second);
  check_list(two, p, 1000);
#else
  SUCCEED("built without OpenMP");
#endif
}

TEST_CASE("needs_rebuild turns true exactly when a particle has moved more than half the skin", "[neighbor]") {
  ParticleStore p = uniform_cloud(500, Vec3::Zero(), Vec3::Constant(8e-3), 0.3e-3, 0.8e-3, 55);
  NeighborList nl;
  nl.skin = 0.2e-3;
  CHECK(nl.needs_rebuild(p));  // never built
  nl.build(p);
  CHECK_FALSE(nl.needs_rebuild(p));

  // Every particle moves 0.49 skin in some direction: no rebuild is needed.
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  const firn::Vec3Array x0 = p.position;
  for (auto& x : p.position) x += 0.49 * nl.skin * Vec3(g(rng), g(rng), g(rng)).normalized();
  CHECK_FALSE(nl.needs_rebuild(p));
  // ... and the list built before is still complete for contacts: every pair now touching
  // (distance < ri + rj) was listed, which is what the half-skin rule guarantees.
  {
    const auto listed_ids = id_pairs(p, listed(nl));
    const auto touching = id_pairs(p, reference_pairs(p, 0.0));
    CHECK(std::includes(listed_ids.begin(), listed_ids.end(), touching.begin(), touching.end()));
  }
  // One particle goes just past half the skin: rebuild.
  p.position[137] = x0[137] + Vec3(0, 0.51 * nl.skin, 0);
  CHECK(nl.needs_rebuild(p));
  p.position[137] = x0[137] + Vec3(0, 0.49 * nl.skin, 0);
  CHECK_FALSE(nl.needs_rebuild(p));
  p.position[499] = x0[499] + Vec3(0.3, 0.3, 0.3) * nl.skin;  // |d| = 0.52 skin along a diagonal
  CHECK(nl.needs_rebuild(p));

  nl.build(p);
  CHECK_FALSE(nl.needs_rebuild(p));
  p.add(Vec3::Zero(), 0.5e-3, 917.0, 0);  // a new particle
  CHECK(nl.needs_rebuild(p));
}

TEST_CASE("neighbour list equals brute force for sizes 1:10 apart (a grid per size level)", "[neighbor][sizes]") {
  // 1 mm spheres among 0.1 and 0.25 mm ones: three levels, each sphere looking into the others'.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ParticleStore p;
  const double edge = 8e-3;
  for (int i = 0; i < 3000; ++i) {
    const double r = i % 50 == 0 ? 0.5e-3 : (i % 5 == 0 ? 0.125e-3 : 0.05e-3);
    p.add(Vec3(u(rng), u(rng), u(rng)) * edge, r, 917.0, 0);
  }
  NeighborList nl;
  nl.skin = 0.02e-3;
  nl.build(p);
  check_list(nl, p, 300);
  SECTION("across a periodic axis") {
    NeighborList wrapped;
    wrapped.skin = nl.skin;
    wrapped.periodic.origin = Vec3::Zero();
    wrapped.periodic.length[0] = edge;
    wrapped.build(p);
    auto want = NeighborList::brute_force(p, wrapped.skin, wrapped.periodic);
    std::sort(want.begin(), want.end());
    CHECK(listed(wrapped) == want);
    CHECK(want.size() > listed(nl).size());  // pairs across the face too
  }
#ifdef _OPENMP
  SECTION("the same list on any thread count") {
    const int saved = omp_get_max_threads();
    NeighborList one;
    one.skin = nl.skin;
    omp_set_num_threads(1);
    one.build(p);
    omp_set_num_threads(saved);
    CHECK(one.first == nl.first);
    CHECK(one.second == nl.second);
  }
#endif
}
