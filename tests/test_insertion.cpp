// Built-in insertion (firn/insertion.hpp): spheres at the rate asked, never overlapping, the same
// spheres on any thread count, from the reference step and after a checkpoint, and the errors for
// a region that cannot take the rate.
#include "physics_helpers.hpp"

#include <firn/state_stream.hpp>

#include <catch2/catch.hpp>

#include "size_statistics.hpp"

#include <algorithm>
#include <cmath>

using firn::Index;
using firn::Vec3;
using namespace firn_test;

namespace {

/// Spheres of 1 mm poured at `rate` from a box 8 mm wide, 20 mm above a floor in a walled box.
std::unique_ptr<firn::Simulation> pour(int threads, double rate = 4000.0) {
  auto cfg = config(5e-6, Vec3(0, 0, -9.81), threads);
  cfg.max_start_overlap = 0.0;  // an inserted sphere overlapping anything stops the run
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice(0.3, 0.3, 0.0, 1e7));
  add_box(*sim, Vec3(-6e-3, -6e-3, 0), Vec3(6e-3, 6e-3, 30e-3), mat, /*lid=*/false);
  firn::Insertion insertion;
  insertion.name = "hopper";
  insertion.region = firn::PackingRegion::box(Vec3(-4e-3, -4e-3, 18e-3), Vec3(4e-3, 4e-3, 22e-3));
  insertion.rate = rate;
  insertion.diameter = 1e-3;
  insertion.density = 917.0;
  insertion.material = mat;
  insertion.velocity = Vec3(0, 0, -0.5);
  insertion.seed = 9;
  insertion.until_count = 120;
  sim->add_insertion(insertion);
  return sim;
}

std::size_t differing(const firn::Simulation& a, const firn::Simulation& b) {
  const firn::ParticleStore &p = a.particles(), &q = b.particles();
  if (p.size() != q.size()) return std::max(p.size(), q.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    differ += p.position[i] != q.position[i] || p.velocity[i] != q.velocity[i] || p.id[i] != q.id[i];
  return differ;
}

}  // namespace

TEST_CASE("an insertion places spheres at its rate, never overlapping, until its count", "[insertion]") {
  auto sim = pour(2);
  const firn::Insertion& hopper = sim->insertions()[0];
  // every: a diameter at the insertion speed (0.5 m/s beats falling a diameter from rest).
  CHECK(hopper.every == Approx(1e-3 / 0.5));
  sim->run_steps(4000);  // 0.02 s: 11 events (at 0, 2, ... 20 ms) of 8 spheres
  CHECK(hopper.events == 11);
  CHECK(hopper.inserted == hopper.due_by(sim->time()));
  CHECK(hopper.inserted == 88);
  CHECK(sim->particles().size() == 88);
  CHECK(hopper.behind == 0);
  // No overlap anywhere when they were placed (start_overlap 0 refuses any), and none in the
  // region's walls: every centre is inside, a radius from its faces.
  sim->run_steps(4000);  // 0.04 s: 168 due, 120 asked for
  CHECK(hopper.inserted == 120);
  CHECK(sim->particles().size() == 120);
}

TEST_CASE("inserted spheres are the same on 1 and 2 threads, from the reference step and after a checkpoint",
          "[insertion][reference][checkpoint]") {
  auto one = pour(1), two = pour(2), reference = pour(1);
  one->run_steps(2400);
  two->run_steps(2400);
  reference->run_reference_steps(2400);
  REQUIRE(one->particles().size() > 20);
  CHECK(differing(*one, *two) == 0);
  CHECK(differing(*one, *reference) == 0);

  firn::StateWriter out;
  two->write_state(out);
  auto resumed = pour(2);
  firn::StateReader in(out.bytes(), "test checkpoint");
  resumed->read_state(in);
  two->run_steps(2400);
  resumed->run_steps(2400);
  CHECK(resumed->insertions()[0].inserted == two->insertions()[0].inserted);
  CHECK(two->insertions()[0].inserted > 20);
  CHECK(differing(*two, *resumed) == 0);
}

TEST_CASE("an insertion stops at until_time, and starts at start", "[insertion]") {
  auto sim = pour(1);
  firn::Insertion late = sim->insertions()[0];
  late.name = "late";
  late.region = firn::PackingRegion::box(Vec3(-4e-3, -4e-3, 24e-3), Vec3(4e-3, 4e-3, 28e-3));
  late.start = 0.01;
  late.until_time = 0.015;
  late.until_count = 1000;
  sim->add_insertion(late);
  sim->run_steps(1600);  // 0.008 s
  CHECK(sim->insertions()[1].inserted == 0);
  sim->run_steps(3200);  // 0.024 s
  CHECK(sim->insertions()[1].inserted == 20);  // 4000 /s over 5 ms
}

TEST_CASE("an insertion region too small for the rate, or that stays full, is refused", "[insertion][errors]") {
  auto sim = make_simulation("hertz_mindlin", config(1e-6));
  const Index mat = sim->materials().add(ice(0.2, 0.3, 0.0, 1e7));
  firn::Insertion insertion;
  insertion.name = "tiny";
  insertion.region = firn::PackingRegion::box(Vec3::Zero(), Vec3(3e-3, 3e-3, 3e-3));
  insertion.diameter = 1e-3;
  insertion.material = mat;
  insertion.rate = 1e6;
  insertion.every = 1e-3;  // 1000 spheres an event in room for 17
  CHECK_THROWS_WITH(sim->add_insertion(insertion), Catch::Contains("insertion 'tiny': 1000 spheres an event") &&
                                                       Catch::Contains("holds at a solid fraction of 0.3 (15)"));
  insertion.every = 0.0;
  CHECK_THROWS_WITH(sim->add_insertion(insertion), Catch::Contains("no velocity and no gravity"));
  insertion.rate = 10000;  // 10 an event, and the spheres stay where they are: the box fills
  insertion.every = 1e-3;
  sim->add_insertion(insertion);
  CHECK_THROWS_WITH(sim->run_steps(20000), Catch::Contains("insertion 'tiny' is") && Catch::Contains("behind its rate"));
  insertion.rate = -1;
  CHECK_THROWS_WITH(sim->add_insertion(insertion), Catch::Contains("rate must be > 0"));
}

namespace {

/// `count` spheres inserted with `sizes` into a large box without gravity (nothing moves: each
/// event's spheres stay where they were put), all in one event.
std::vector<double> inserted_diameters(const firn::SizeDistribution& sizes, std::size_t count) {
  auto sim = make_simulation("hertz_mindlin", config(1e-6));
  const Index mat = sim->materials().add(ice(0.2, 0.3, 0.0, 1e7));
  firn::Insertion insertion;
  insertion.name = "sizes";
  insertion.region = firn::PackingRegion::box(Vec3::Zero(), Vec3(0.06, 0.06, 0.06));
  insertion.sizes = sizes;
  insertion.material = mat;
  insertion.rate = static_cast<double>(count) / 1e-3;
  insertion.every = 1e-3;
  insertion.until_count = count;
  insertion.seed = 3;
  sim->add_insertion(insertion);
  sim->run_steps(2);
  std::vector<double> d;
  for (double r : sim->particles().radius) d.push_back(2 * r);
  return d;
}

}  // namespace

TEST_CASE("inserted sizes follow mass fractions and a cut lognormal (Kolmogorov-Smirnov)", "[insertion][sizes]") {
  SECTION("mass fractions") {
    firn::SizeDistribution sizes;
    sizes.kind = firn::SizeDistribution::Kind::fractions;
    sizes.fractions = {{0.5e-3, 0.5}, {1e-3, 0.5}};  // half the mass each: 8 small spheres per large one
    const std::vector<double> d = inserted_diameters(sizes, 900);
    REQUIRE(d.size() == 900);
    double small_mass = 0, mass = 0;
    std::size_t small = 0;
    for (double x : d) {
      mass += x * x * x;
      if (x < 0.75e-3) small_mass += x * x * x, ++small;
    }
    const double share = static_cast<double>(small) / 900.0;  // by number: 8/9
    CHECK(std::abs(share - 8.0 / 9.0) < 4 * std::sqrt(8.0 / 81.0 / 900.0));
    CHECK(small_mass / mass == Approx(0.5).margin(0.08));
    CHECK(sizes.mean_volume() == Approx(firn::pi / 6 * 1e-9 / 4.5).epsilon(1e-12));  // 1 mm^3 ... / (4 + 0.5)
  }
  SECTION("lognormal cut to [min, max]") {
    firn::SizeDistribution sizes;
    sizes.kind = firn::SizeDistribution::Kind::lognormal;
    sizes.median = 1e-3;
    sizes.sigma = 0.3;
    sizes.min = 0.6e-3;
    sizes.max = 1.8e-3;
    std::vector<double> d = inserted_diameters(sizes, 800);
    REQUIRE(d.size() == 800);
    std::sort(d.begin(), d.end());
    CHECK(d.front() >= sizes.min);
    CHECK(d.back() <= sizes.max);
    // The cut lognormal's distribution function against the sample's: the KS statistic below its
    // 1 % critical value 1.63 / sqrt(n).
    CHECK(firn_test::lognormal_ks_statistic(d, sizes) < 1.63 / std::sqrt(static_cast<double>(d.size())));
  }
  SECTION("fractions that do not add up to 1 are refused") {
    auto sim = make_simulation("hertz_mindlin", config(1e-6));
    firn::Insertion insertion;
    insertion.name = "bad";
    insertion.region = firn::PackingRegion::box(Vec3::Zero(), Vec3::Constant(0.01));
    insertion.sizes.kind = firn::SizeDistribution::Kind::fractions;
    insertion.sizes.fractions = {{0.5e-3, 0.5}, {1e-3, 0.4}};
    insertion.rate = 100;
    CHECK_THROWS_WITH(sim->add_insertion(insertion), Catch::Contains("insertion 'bad': sizes: the mass fractions add up to 0.9, not 1"));
  }
}

TEST_CASE("sim:bond's distance follows each pair's sizes", "[insertion][sizes][bond]") {
  // Two pairs 1.05 contact distances apart: small spheres (0.25 mm) and large ones (1 mm). A
  // threshold of 1.1 diameters of the smallest sphere would bond only the small pair.
  auto sim = make_simulation("hertz_mindlin", config(1e-7));
  const Index mat = sim->materials().add(ice());
  auto& p = sim->particles();
  p.add(Vec3(0, 0, 0), 0.25e-3, 917, mat);
  p.add(Vec3(1.05 * 0.5e-3, 0, 0), 0.25e-3, 917, mat);
  p.add(Vec3(0, 0.01, 0), 1e-3, 917, mat);
  p.add(Vec3(1.05 * 2e-3, 0.01, 0), 1e-3, 917, mat);
  p.add(Vec3(0, 0.02, 0), 0.25e-3, 917, mat);  // 1.2 contact distances from its neighbour: no bond
  p.add(Vec3(1.2 * 1.25e-3, 0.02, 0), 1e-3, 917, mat);
  firn::BondParameters bond;
  CHECK(sim->add_bonds_within({0, 1, 2, 3, 4, 5}, 1.1, bond) == 2);
  CHECK(sim->bonds().first[1] == 2);
  CHECK(sim->bonds().second[1] == 3);
  CHECK(sim->bonds().radius[1] == Approx(0.2 * 1e-3));  // ratio x the smaller radius (equal here)
}
