// The automatic skin (config skin 0): the cost model that chooses it, and runs that change
// it as they go. A skin only decides which pairs are tested, never which touch, so a run
// whose skin changes must give the same particles, bit for bit, as one with a fixed skin
// (without re-sorts, which renumber the particles at list builds).
#include "physics_helpers.hpp"
#include "scattering_spheres.hpp"
#include "tool_helpers.hpp"

#include <catch2/catch.hpp>

#include <firn/neighbor.hpp>

#include <cmath>
#include <limits>
#include <random>

using firn::Index;
using firn::Vec3;
using namespace firn_test;

TEST_CASE("balanced_skin is where the idle pairs' tests and the list builds cost the same per step", "[neighbor]") {
  const double skin = 1.5e-4, travel = 3e-8;  // m, m per step
  const std::size_t particles = 5000, idle = 7000;
  // The model: idle pairs in proportion to the skin, a list that lasts (s / 2) / travel steps.
  const auto tests_per_step = [&](double s) {
    const double idle_pairs = static_cast<double>(idle) * s / skin;
    const double builds = firn::rebuild_cost_in_pair_tests * static_cast<double>(particles) / (0.5 * s / travel);
    return std::pair{idle_pairs, builds};
  };
  const double best = firn::balanced_skin(skin, particles, idle, travel);
  const auto [idle_at_best, builds_at_best] = tests_per_step(best);
  CHECK_THAT(idle_at_best, Catch::Matchers::WithinRel(builds_at_best, 1e-12));
  const auto total = [&](double s) {
    const auto [a, b] = tests_per_step(s);
    return a + b;
  };
  CHECK(total(best) < total(0.9 * best));
  CHECK(total(best) < total(1.1 * best));
  // Four times faster particles: twice the skin.
  CHECK_THAT(firn::balanced_skin(skin, particles, idle, 4 * travel), Catch::Matchers::WithinRel(2 * best, 1e-12));
  CHECK(firn::balanced_skin(skin, particles, 0, travel) == std::numeric_limits<double>::infinity());
}


TEST_CASE("an automatic skin shrinks for slow spheres, and the run equals one with a fixed skin bit for bit",
          "[neighbor][parallel]") {
  const double start_skin = 0.3 * 0.5e-3;  // what the automatic skin starts from: 0.3 x the largest radius
  auto fixed = scattering_spheres(start_skin, 1);
  auto automatic = scattering_spheres(0.0, 1);
  auto automatic_two = scattering_spheres(0.0, 2);
  std::size_t most_touching = 0, most_wall_touching = 0;
  for (int block = 0; block < 60; ++block) {
    for (auto* sim : {fixed.get(), automatic.get(), automatic_two.get()}) sim->run_steps(100);
    most_touching = std::max(most_touching, fixed->stats().pairs_touching);
    most_wall_touching = std::max(most_wall_touching, fixed->stats().wall_touching);
  }
  INFO("fixed skin " << fixed->config().skin << " m: " << fixed->stats().rebuilds << " builds, "
                     << fixed->stats().pairs_listed << " pairs listed; automatic " << automatic->config().skin
                     << " m: " << automatic->stats().rebuilds << " builds, " << automatic->stats().pairs_listed
                     << " listed; at most " << most_touching << " pairs and " << most_wall_touching
                     << " wall contacts touching");
  // Spheres met spheres and walls, so a contact missed by a list would change the run.
  REQUIRE(most_touching > 20);
  REQUIRE(most_wall_touching > 20);
  // The automatic skin shrank (reviews of a list that lasted, rebuilds with what they saw) and
  // its lists held fewer pairs, rebuilt more often.
  CHECK(automatic->config().skin < 0.5 * start_skin);
  CHECK(automatic->config().skin >= 0.02 * 0.5e-3);
  CHECK(automatic->stats().pairs_listed < fixed->stats().pairs_listed);
  CHECK(automatic->stats().rebuilds > fixed->stats().rebuilds + 2);
  // Same skins and lists on two threads.
  CHECK(automatic_two->config().skin == automatic->config().skin);
  CHECK(automatic_two->stats().rebuilds == automatic->stats().rebuilds);
  // Every particle the same, bit for bit.
  CHECK(differing_particles(*fixed, *automatic) == 0);
  CHECK(differing_particles(*automatic, *automatic_two) == 0);
}

TEST_CASE("with a meshed tool too, an automatic skin gives the same run as a fixed one bit for bit", "[neighbor][tools]") {
  auto fixed = scattering_spheres(0.3 * 0.5e-3, 1, /*plate=*/true);
  auto automatic = scattering_spheres(0.0, 2, /*plate=*/true);
  std::size_t most_tool_touching = 0;
  for (int block = 0; block < 50; ++block) {
    fixed->run_steps(100);
    automatic->run_steps(100);
    most_tool_touching = std::max(most_tool_touching, fixed->stats().tool_touching);
  }
  INFO("fixed: " << fixed->stats().rebuilds << " builds; automatic (skin " << automatic->config().skin
                 << " m): " << automatic->stats().rebuilds << " builds; at most " << most_tool_touching
                 << " tool contacts");
  REQUIRE(most_tool_touching > 10);
  CHECK(automatic->stats().rebuilds > fixed->stats().rebuilds + 2);
  CHECK(differing_particles(*fixed, *automatic) == 0);
  CHECK(fixed->tools()[0].force == automatic->tools()[0].force);
}
