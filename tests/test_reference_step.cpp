// The plain reference step (Simulation::run_reference_steps: one thread, one particle at a
// time, each phase in turn) against the production step (threads, chunks, fused passes,
// lanes) on granular, bonded and tool scenes: the same particles bit for bit. Only the walls'
// reaction forces are summed in another grouping (by chunk in the production step), so they
// agree to rounding.
#include "bond_helpers.hpp"
#include "physics_helpers.hpp"
#include "sample_scenes.hpp"
#include "scattering_spheres.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

using firn::Index;
using firn::Vec3;
using namespace firn_test;

namespace {

/// The particles of two runs, compared field by field: how many differ anywhere.
std::size_t differing_states(const firn::Simulation& a, const firn::Simulation& b) {
  const firn::ParticleStore &p = a.particles(), &q = b.particles();
  REQUIRE(p.size() == q.size());
  std::size_t differ = differing_particles(a, b);
  for (std::size_t i = 0; i < p.size(); ++i)
    differ += p.force[i] != q.force[i] || p.torque[i] != q.torque[i] || p.id[i] != q.id[i];
  return differ;
}

/// The largest difference between the two runs' wall forces, relative to the largest wall force.
double wall_force_difference(const firn::Simulation& a, const firn::Simulation& b) {
  double most = 0.0, scale = 0.0;
  for (std::size_t w = 0; w < a.walls().size(); ++w) {
    most = std::max(most, (a.walls()[w].force - b.walls()[w].force).norm());
    scale = std::max(scale, a.walls()[w].force.norm());
  }
  return scale > 0.0 ? most / scale : most;
}

std::unique_ptr<firn::Simulation> settling(int threads) { return settling_box(config(1e-5, Vec3(0, 0, -9.81), threads)); }
std::unique_ptr<firn::Simulation> crushed_sample(int threads) {
  return firn_test::crushed_sample(config(2e-7, Vec3(0, 0, -9.81), threads));
}

/// Runs `production` with the production step and `reference` with the reference step, in blocks,
/// and returns the block after which they first differ (-1: never).
int first_differing_block(firn::Simulation& production, firn::Simulation& reference, int blocks, int steps) {
  for (int b = 0; b < blocks; ++b) {
    production.run_steps(steps);
    reference.run_reference_steps(steps);
    if (differing_states(production, reference) != 0) return b;
  }
  return -1;
}

struct SavedThreads {
#ifdef _OPENMP
  int saved = omp_get_max_threads();
  ~SavedThreads() { omp_set_num_threads(saved); }
#endif
};

}  // namespace

TEST_CASE("the reference step gives a settling run's particles bit for bit", "[reference][parallel]") {
  SavedThreads restore;
  auto production = settling(2);
  auto reference = settling(1);
  CHECK(first_differing_block(*production, *reference, 30, 100) == -1);
  INFO(production->stats().rebuilds << " builds, " << production->stats().sorts << " re-sorts, "
                                    << production->stats().pairs_touching << " pairs touching");
  CHECK(production->stats().sorts >= 1);
  CHECK(production->stats().pairs_touching > 300);
  CHECK(production->stats().rebuilds == reference->stats().rebuilds);
  CHECK(production->config().skin == reference->config().skin);
  CHECK(wall_force_difference(*production, *reference) < 1e-12);
}

TEST_CASE("the reference step gives a crushed bonded sample's particles and bonds bit for bit",
          "[reference][bonds][parallel]") {
  SavedThreads restore;
  auto production = crushed_sample(2);
  auto reference = crushed_sample(1);
  CHECK(first_differing_block(*production, *reference, 35, 10) == -1);  // until about a third have broken
  const auto &a = production->bonds(), &b = reference->bonds();
  REQUIRE(a.size() == b.size());
  std::size_t broken = 0, differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    broken += a.broken[k];
    differ += a.broken[k] != b.broken[k] || a.normal_force[k] != b.normal_force[k] ||
              a.shear_force[k] != b.shear_force[k] || a.bend_moment[k] != b.bend_moment[k];
  }
  INFO(broken << " of " << a.size() << " bonds broken");
  CHECK(broken > 10);
  CHECK(broken < a.size());
  CHECK(differ == 0);
  CHECK(production->stats().wall_touching > 10);
  CHECK(wall_force_difference(*production, *reference) < 1e-12);
}

TEST_CASE("the reference step gives the particles and the tool force under a meshed plate bit for bit",
          "[reference][tools][parallel]") {
  SavedThreads restore;
  auto production = scattering_spheres(0.0, 2, /*plate=*/true);
  auto reference = scattering_spheres(0.0, 1, /*plate=*/true);
  std::size_t most_tool_touching = 0;
  int differs_at = -1;
  for (int block = 0; block < 40 && differs_at < 0; ++block) {
    differs_at = first_differing_block(*production, *reference, 1, 100) < 0 ? -1 : block;
    most_tool_touching = std::max(most_tool_touching, production->stats().tool_touching);
  }
  CHECK(differs_at == -1);
  REQUIRE(most_tool_touching > 10);
  CHECK(production->tools()[0].force == reference->tools()[0].force);
  CHECK(production->tools()[0].torque == reference->tools()[0].torque);
}

TEST_CASE("the comparison of the reference step sees a changed step", "[reference]") {
  // A test that cannot fail proves nothing: one step more on one side must show.
  auto production = settling(1);
  auto reference = settling(1);
  production->run_steps(201);
  reference->run_reference_steps(200);
  CHECK(differing_states(*production, *reference) > 0);
}
