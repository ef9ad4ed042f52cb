// Thread-count independence: the same settling run with 1, 2 and 3 OpenMP threads ends
// with the same positions (DESIGN.md: "results do not depend on the thread count beyond
// rounding"; Firn's are the same bit for bit).
#include "physics_helpers.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>

#ifdef _OPENMP
#include <omp.h>
#endif

using firn::Index;
using firn::Vec3;
using namespace firn_test;

namespace {

struct Run {
  std::map<std::int64_t, Vec3> position;  // by stable id
  double seconds = 0;
  int threads = 0;
  std::size_t rebuilds = 0, sorts = 0, touching = 0;
  double ke = 0;
};

/// 2,000 soft ice spheres (E = 10 MPa, so that a 1e-5 s step is safe) dropped from a
/// jittered lattice into a box of plane walls, 10,000 steps (0.1 s: they fall, hit the
/// floor and pile up).
Run settle(int threads, std::int64_t steps) {
  const firn::Material m = ice(0.2, 0.3, 0.0, 1e7);
  auto cfg = config(1e-5, Vec3(0, 0, -9.81), threads);
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(m);
  const double spacing = 1.1e-3;
  const int nx = 10, ny = 10, nz = 20;
  add_box(*sim, Vec3::Zero(), spacing * Vec3(nx, ny, nz + 2), mat);
  for (const auto& [x, r] : jittered_lattice(nx, ny, nz, Vec3::Zero(), spacing, 0.4e-3, 0.5e-3, 2024))
    sim->particles().add(x, r, m.density, mat);
  sim->prepare();
  REQUIRE(sim->time_step_report().fraction() < 1.0);
  Run out;
  out.threads = sim->threads();
  const auto t0 = std::chrono::steady_clock::now();
  sim->run_steps(steps);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& p = sim->particles();
  for (std::size_t i = 0; i < p.size(); ++i) out.position[p.id[i]] = p.position[i];
  out.rebuilds = sim->stats().rebuilds;
  out.sorts = sim->stats().sorts;
  out.touching = sim->stats().pairs_touching + sim->stats().wall_touching;
  out.ke = sim->kinetic_energy();
  return out;
}

}  // namespace

TEST_CASE("a settling run gives the same positions bit for bit with 1, 2 and 3 threads", "[parallel]") {
#ifndef _OPENMP
  SUCCEED("built without OpenMP: nothing to compare");
#else
  const int saved = omp_get_max_threads();
  const std::int64_t steps = 10000;
  // Simulation applies SimulationConfig::threads with omp_set_num_threads (process-wide),
  // so the two runs go one after the other.
  const Run one = settle(1, steps);
  const Run two = settle(2, steps);
  const Run three = settle(3, steps);  // more threads than this machine's cores: shares are stolen
  omp_set_num_threads(saved);
  REQUIRE(one.threads == 1);
  REQUIRE(two.threads == 2);
  REQUIRE(three.threads == 3);
  REQUIRE(one.position.size() == 2000);
  REQUIRE(two.position.size() == one.position.size());
  const double box = 1.1e-3 * 22;  // the box's largest edge
  double worst = 0;
  bool same = true;
  for (const auto& [id, x] : one.position) {
    worst = std::max(worst, (two.position.at(id) - x).norm() / box);
    same = same && two.position.at(id) == x && three.position.at(id) == x;
  }
  if (std::getenv("FIRN_TEST_VERBOSE"))
    std::cerr << "parallel: " << steps << " steps of 2000 particles: 1 thread " << one.seconds << " s, 2 threads "
              << two.seconds << " s; max position difference / box " << worst << "; rebuilds " << one.rebuilds
              << "/" << two.rebuilds << ", sorts " << one.sorts << ", contacts at the end " << one.touching << "/"
              << two.touching << ", KE " << one.ke << "/" << two.ke << '\n';
  // It really ran: the packing piled up with many contacts and re-sorted on the way.
  CHECK(one.touching > 2000);
  CHECK(one.sorts >= 1);
  CHECK(one.rebuilds == two.rebuilds);
  CHECK(worst < 1e-9);  // what issue 3 asks for
  // What the solver gives: its chunks of work do not depend on the number of threads, and each
  // particle's sums keep their order (docs/model.md, Parallelism).
  CHECK(same);
#endif
}

TEST_CASE("a fixed thread count reproduces a settling run bit for bit", "[parallel]") {
  // Tells a race (different results at the same thread count) from rounding differences
  // between thread counts. 3,000 steps: the spheres have reached the floor and collide.
#ifndef _OPENMP
  SUCCEED("built without OpenMP: nothing to compare");
#else
  const int saved = omp_get_max_threads();
  const Run a = settle(2, 3000);
  const Run b = settle(2, 3000);
  omp_set_num_threads(saved);
  REQUIRE(a.threads == 2);
  CHECK(a.touching > 100);
  bool same = true;
  for (const auto& [id, x] : a.position) same = same && b.position.at(id) == x;
  CHECK(same);
#endif
}
