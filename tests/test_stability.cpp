// The watchdog: a run that blows up stops with a message naming the step, the
// particle and the likely cause, never with silent NaN.
#include "bond_helpers.hpp"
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

namespace {

/// Two free ice spheres (radius 0.5 mm, 0.05 mm apart, no contact) joined by an undamped
/// bond, vibrating along it at 1e-4 m/s, with the step `omega_dt` / omega of the bond's
/// axial mode (omega^2 = 2 kn A / m). Velocity Verlet is stable below omega dt = 2.
std::unique_ptr<firn::Simulation> vibrating_bond(double omega_dt) {
  const double r = 5e-4, gap = 5e-5, rest = 2 * r + gap;
  firn::BondParameters bond;
  bond.radius_ratio = 0.2;
  bond.normal_strength = bond.shear_strength = 1e12;  // never breaks
  const double area = firn::pi * std::pow(bond.radius_ratio * r, 2);
  const double mass = 917.0 * 4.0 / 3.0 * firn::pi * r * r * r;
  const double omega = std::sqrt(2.0 * bond.normal_stiffness * area / mass);
  firn::SimulationConfig c = config(omega_dt / omega);
  c.unsafe_timestep = true;
  c.sort_every = 0;
  auto sim = make_simulation("hertz_mindlin", c);
  const firn::Index mat = sim->materials().add(ice());
  sim->particles().add(Vec3(0.5 * rest, 0, 0), r, 917, mat, Vec3(5e-5, 0, 0));
  sim->particles().add(Vec3(-0.5 * rest, 0, 0), r, 917, mat, Vec3(-5e-5, 0, 0));
  sim->set_bond_law(make_bond_law());
  sim->add_bonds({0, 1}, rest * 1.01, bond);
  return sim;
}

}  // namespace

TEST_CASE("energy growing without work put in stops the run before any speed runs away", "[stability]") {
  // omega dt = 2 (1 + 1.1e-6): the axial mode grows by about 0.3 % a step, so its energy
  // rises twentyfold per 500 steps while the spheres stay far below the runaway speed.
  auto sim = vibrating_bond(2.0 * (1.0 + 1.1e-6));
  std::string message;
  std::int64_t stopped_at = -1;
  try {
    sim->run_steps(6000);
  } catch (const firn::BlowUp& e) {
    message = e.what();
    stopped_at = sim->step_count();
  }
  INFO(message);
  REQUIRE(stopped_at > 0);
  CHECK(stopped_at <= 2000);
  CHECK(sim->max_speed() < 1.0);  // the runaway-speed check (>= 100 m/s) would not have fired yet
  CHECK_THAT(message, Catch::Matchers::Contains("kinetic energy grew from"));
  CHECK_THAT(message, Catch::Matchers::Contains("energy created by the integration"));
  CHECK_THAT(message, Catch::Matchers::Contains("Likely cause: the time step"));
}

TEST_CASE("the same vibration just below the stability limit runs on", "[stability]") {
  auto sim = vibrating_bond(2.0 * (1.0 - 1e-3));
  const double start = sim->kinetic_energy();
  REQUIRE_NOTHROW(sim->run_steps(6000));
  CHECK(sim->max_speed() < 1e-3);
  CHECK(start > 0);
}

TEST_CASE("a sphere crossing more than the skin in one step beside a neighbour stops the run", "[stability]") {
  // 50 m/s at 1e-5 s: 0.5 mm a step against a skin of 0.15 mm; below the runaway speed.
  auto cfg = config(1e-5);
  cfg.unsafe_timestep = true;
  auto sim = make_simulation("hertz_mindlin", cfg);
  sim->materials().add(ice());
  sim->particles().add(Vec3(0, 0, 0), 5e-4, 917, 0, Vec3(50, 0, 0));
  sim->particles().add(Vec3(0.1, 0, 0), 5e-4, 917, 0);
  std::string message;
  try {
    sim->run_steps(2000);
  } catch (const firn::BlowUp& e) {
    message = e.what();
  }
  INFO(message);
  // It flies alone for 198 steps (allowed), and is stopped as it reaches the other one.
  CHECK_THAT(message, Catch::Matchers::Contains("beside its neighbours, more than 0.00015 m (the neighbour list's skin"));
  CHECK_THAT(message, Catch::Matchers::Contains("particle id 0"));
  CHECK(sim->step_count() > 150);
}
