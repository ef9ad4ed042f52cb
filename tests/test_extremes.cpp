// Stability at the extremes of the parameters a user may choose: each case either
// stays finite and bounded, or is refused at the start, or is stopped by the
// watchdog with a located message. None ends in NaN.
#include "physics_helpers.hpp"
#include "tool_helpers.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <string>

using namespace firn_test;
using firn::Index;
using firn::Vec3;

namespace {

constexpr double g = 9.81, R = 5e-4;

enum class Outcome { finite, refused, stopped };

const char* name_of(Outcome o) { return o == Outcome::finite ? "finite" : o == Outcome::refused ? "refused" : "stopped"; }

/// Runs `steps` steps. A refusal (at prepare) and a watchdog stop must explain
/// themselves; a finished run must be finite with its kinetic energy below `energy_bound` (J).
Outcome run_and_classify(firn::Simulation& sim, long steps, double energy_bound, const std::string& what) {
  try {
    sim.prepare();
  } catch (const firn::Error& e) {
    const std::string m = e.what();
    INFO(what << ": " << m);
    CHECK_THAT(m, Catch::Contains("critical"));
    return Outcome::refused;
  }
  try {
    sim.run_steps(steps);
  } catch (const firn::BlowUp& e) {
    const std::string m = e.what();
    INFO(what << ": " << m);
    CHECK_THAT(m, Catch::Contains("blew up") && Catch::Contains("particle id") && Catch::Contains("step "));
    return Outcome::stopped;
  }
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    INFO(what << ": particle " << i);
    REQUIRE(p.position[i].allFinite());
    REQUIRE(p.velocity[i].allFinite());
    REQUIRE(p.angular_velocity[i].allFinite());
  }
  INFO(what << ": kinetic energy " << sim.kinetic_energy() << " J, bound " << energy_bound << " J");
  CHECK(sim.kinetic_energy() <= energy_bound);
  return Outcome::finite;
}

/// 27 spheres dropped into a box of walls, at `fraction` of the critical step. Softened ice
/// (E = 10 MPa) so that 20,000 steps cover the fall and the settling (0.1 s).
std::unique_ptr<firn::Simulation> pile(const firn::Material& m, double fraction, bool unsafe = false,
                                       const std::string& rolling = "epsd2") {
  double critical = 0;
  for (int pass = 0; pass < 2; ++pass) {
    auto cfg = config(pass == 0 ? 1e-9 : fraction * critical, Vec3(0, 0, -g));
    cfg.unsafe_timestep = unsafe;
    cfg.expected_speed = 0.5;
    auto sim = make_simulation("hertz_mindlin", cfg, {{"rolling", rolling}});
    const Index mat = sim->materials().add(m);
    add_box(*sim, Vec3(0, 0, 0), Vec3(0.004, 0.004, 0.02), mat);
    for (const auto& [x, r] : jittered_lattice(3, 3, 3, Vec3(0, 0, 0.001), 1.3e-3, 0.9 * R, R, 11))
      sim->particles().add(x, r, m.density, mat);
    if (pass == 1) return sim;
    sim->prepare();
    critical = sim->time_step_report().critical;
  }
  return nullptr;
}

/// Kinetic energy a pile may have at most: all its potential energy over the box height, freed.
double pile_energy_bound(const firn::Simulation& sim) {
  double e = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) e += sim.particles().mass[i] * g * 0.02;
  return e;
}

}  // namespace

TEST_CASE("restitution, friction and rolling friction at their extremes stay finite and bounded",
          "[stability][extremes]") {
  struct Case {
    std::string what;
    double restitution, friction, rolling;
  };
  const std::vector<Case> cases = {
      {"restitution 0.001", 0.001, 0.3, 0.1}, {"restitution 1", 1.0, 0.3, 0.1}, {"friction 0", 0.5, 0.0, 0.1},
      {"friction 1", 0.5, 1.0, 0.1},          {"rolling friction 0", 0.5, 0.3, 0.0},
      {"rolling friction 1", 0.5, 0.3, 1.0}};
  for (const auto& c : cases) {
    auto sim = pile(ice(c.restitution, c.friction, c.rolling, 1e7), 0.2);
    const Outcome o = run_and_classify(*sim, 20000, pile_energy_bound(*sim), c.what);
    std::cout << "extreme " << c.what << ": " << name_of(o) << ", kinetic energy " << sim->kinetic_energy() << " J\n";
    CHECK(o == Outcome::finite);
  }
}

TEST_CASE("steps at 0.9 and 1.1 of the critical one: the first runs, the second is refused or stopped",
          "[stability][extremes]") {
  auto below = pile(ice(0.2, 0.3, 0.1, 1e7), 0.9);
  CHECK(run_and_classify(*below, 20000, pile_energy_bound(*below), "0.9 x critical") == Outcome::finite);
  auto above = pile(ice(0.2, 0.3, 0.1, 1e7), 1.1);
  CHECK(run_and_classify(*above, 20000, pile_energy_bound(*above), "1.1 x critical") == Outcome::refused);
  // Forced: it may survive (the critical step has a margin) or be stopped; never NaN.
  auto forced = pile(ice(0.2, 0.3, 0.1, 1e7), 1.1, /*unsafe=*/true);
  const Outcome o = run_and_classify(*forced, 20000, 10 * pile_energy_bound(*forced), "1.1 x critical, forced");
  std::cout << "extreme 1.1 x critical, forced: " << name_of(o) << "\n";
}

namespace {

/// A bonded block of 4 x 4 x 3 spheres at the paper's 1e-7 s step and 90 GPa-reading bonds.
std::unique_ptr<firn::Simulation> bonded_block(double ratio, double dt, const Vec3& tool_velocity = Vec3::Zero()) {
  auto cfg = config(dt, Vec3(0, 0, -g));
  cfg.expected_speed = std::max(0.1, tool_velocity.norm());
  auto sim = make_simulation("hertz_mindlin", cfg);
  sim->set_bond_law(registry().create_bond("parallel_bond"));
  const Index mat = sim->materials().add(ice());
  std::vector<Index> all;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) all.push_back(sim->particles().add(Vec3(i, j, k + 0.5) * 2 * R + Vec3(R, R, 0), R, 917, mat));
  firn::BondParameters bond;
  bond.radius_ratio = ratio;
  bond.normal_stiffness = 9e10;
  sim->add_bonds(all, 2.2 * R, bond);
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  if (tool_velocity.norm() > 0) {
    // A plate 0.1 mm above the block, driven into it.
    firn::Tool plate = make_tool("plate", plate_mesh(0.01, 2), mat, Vec3(0, 0, 6 * R + 1e-4));
    plate.set_motion(constant_motion(tool_velocity), 0.0);
    sim->add_tool(std::move(plate));
  }
  return sim;
}

}  // namespace

TEST_CASE("bond ratio 0.05 and 0.5 at the paper's stiffness, and a tool at 10 m/s into a bonded bed",
          "[stability][extremes][bonds]") {
  for (double ratio : {0.05, 0.5}) {
    auto sim = bonded_block(ratio, 1e-7);
    const std::string what = "bond ratio " + std::to_string(ratio);
    const Outcome o = run_and_classify(*sim, 5000, 1e-3, what);
    std::cout << "extreme " << what << ": " << name_of(o) << " (critical step " << sim->time_step_report().critical
              << " s, bonds intact " << sim->bonds().intact() << " of " << sim->bonds().size() << ")\n";
    CHECK(o != Outcome::stopped);
  }
  // 10 m/s: 100 times a plow's speed, 1 mm into the 3 mm block (the spheres escape sideways).
  // Pushed by a wall at 10 m/s a sphere leaves at 20 m/s at most: that bounds the energy.
  auto fast = bonded_block(0.2, 1e-7, Vec3(0, 0, -10));
  double bound = 0;
  for (std::size_t i = 0; i < fast->particles().size(); ++i) bound += 0.5 * fast->particles().mass[i] * 20.0 * 20.0;
  const Outcome o = run_and_classify(*fast, 1000, bound, "tool at 10 m/s");
  std::cout << "extreme tool at 10 m/s: " << name_of(o) << ", critical step " << fast->time_step_report().critical
            << " s, bonds intact " << fast->bonds().intact() << " of " << fast->bonds().size() << "\n";
  if (o == Outcome::refused) {
    // Then at the critical step's half it must run.
    const double dt = 0.5 * fast->time_step_report().critical;
    auto slower = bonded_block(0.2, dt, Vec3(0, 0, -10));
    CHECK(run_and_classify(*slower, static_cast<long>(1e-4 / dt), bound, "tool at 10 m/s, half critical") ==
          Outcome::finite);
  }
}

TEST_CASE("a sphere behind a finite wall went around its edge: no contact; behind an infinite one: pushed out",
          "[walls][extremes]") {
  firn::Wall wall;
  wall.plane.point = Vec3(0, 0, 0.1);
  wall.plane.normal = Vec3(0, 1, 0);  // the snow is on +y
  const double r = 0.01;
  // Infinite: a centre 2 mm behind the plane overlaps by r + 2 mm and is pushed back to +y.
  auto behind = wall.hit(Vec3(0, -0.002, 0.05), r);
  REQUIRE(behind);
  CHECK(behind->overlap == Approx(0.012));
  CHECK(behind->normal.y() == Approx(1.0));
  // A rectangle 0.2 m high (z from 0 to 0.2): in front, within its extent, it touches as the plane does.
  wall.plane.axis_u = Vec3(1, 0, 0);
  wall.plane.half_u = 0.5;
  wall.plane.half_v = 0.1;
  auto front = wall.hit(Vec3(0, 0.004, 0.05), r);
  REQUIRE(front);
  CHECK(front->overlap == Approx(0.006));
  // Behind it (a grain that spilled over its top and fell back below the top edge): no contact.
  CHECK_FALSE(wall.hit(Vec3(0, -0.002, 0.199), r));
  CHECK_FALSE(wall.hit(Vec3(0, -1e-9, 0.05), r));
}
