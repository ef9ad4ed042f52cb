// The watchdog: a run that blows up stops with a message naming the step, the
// particle and the likely cause, never with silent NaN.
#include "physics_helpers.hpp"

#include <catch2/catch.hpp>

#include <limits>

using namespace firn_test;
using firn::Vec3;

namespace {

/// Two ice spheres meeting head-on at 1 m/s with the step `fraction` x critical.
std::unique_ptr<firn::Simulation> impact(double fraction) {
  double critical = 0;
  {
    auto probe = make_simulation("hertz_mindlin", config(1e-12));
    probe->materials().add(ice());
    probe->particles().add(Vec3(-0.0006, 0, 0), 5e-4, 917, 0, Vec3(1, 0, 0));
    probe->particles().add(Vec3(0.0006, 0, 0), 5e-4, 917, 0);
    probe->prepare();
    critical = probe->time_step_report().critical;
  }
  auto cfg = config(fraction * critical);
  cfg.unsafe_timestep = true;
  cfg.expected_speed = 1.0;
  auto sim = make_simulation("hertz_mindlin", cfg);
  sim->materials().add(ice());
  sim->particles().add(Vec3(-0.0006, 0, 0), 5e-4, 917, 0, Vec3(1, 0, 0));
  sim->particles().add(Vec3(0.0006, 0, 0), 5e-4, 917, 0);
  return sim;
}

}  // namespace

TEST_CASE("a step far above critical stops with a located message, not NaN", "[stability]") {
  auto sim = impact(30.0);
  try {
    sim->run_steps(20000);
    FAIL("a step 30 x critical ran on: speed " << sim->max_speed());
  } catch (const firn::Error& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::Contains("blew up"));
    CHECK_THAT(msg, Catch::Contains("particle id"));
    CHECK_THAT(msg, Catch::Contains("step "));
    CHECK_THAT(msg, Catch::Contains("x the critical"));
  }
}

TEST_CASE("a step below critical stays finite and bounded", "[stability]") {
  auto sim = impact(0.9);
  const double e0 = sim->kinetic_energy();
  sim->run_steps(3000);
  CHECK(std::isfinite(sim->kinetic_energy()));
  CHECK(sim->kinetic_energy() <= 1.01 * e0);  // e = 0.2: the impact only removes energy
}

TEST_CASE("a non-finite value is caught within 1000 steps and named", "[stability]") {
  auto sim = impact(0.1);
  sim->prepare();
  sim->particles().velocity[1].y() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(sim->run_steps(1000), Catch::Contains("not a number") && Catch::Contains("blew up"));
}
