// Parallel bonds (Potyondy & Cundall 2004; DESIGN.md "Physics") against beam theory:
// a bonded pair in tension, compression, shear, twist and bending up to failure, a
// rigidly spinning pair (objectivity), a cantilever chain against Euler-Bernoulli,
// Newton's third law and thread independence on a bonded packing, and the bond
// time-step limit.
//
// The pair tests impose the motion: both spheres are fixed (not integrated) and the
// test moves them (bond_helpers.hpp, drive()), so the bond law sees an exactly known
// relative displacement and rotation. The spheres sit with a gap of R/10 between their
// surfaces rather than touching: (1) the Hertz contact law never acts, so the particle
// forces are the bond forces alone, also in compression up to 1.5 x the strength;
// (2) the rest length L = 2R + gap differs from 2R by 5 %, so the checks tell kn = Eb / L
// (the bond's own length) from kn = Eb / (2R). Nothing else depends on the gap: the bond
// law puts the contact point in the middle of the gap, at a = R + gap/2 = L/2 from each centre.
#include "bond_helpers.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <limits>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

using firn::Index;
using firn::Vec3;
using namespace firn_test;

namespace {

constexpr double R = 1e-3;        // sphere radius, m
constexpr double GAP = 0.1e-3;    // surface gap of the pair, m
constexpr double L = 2 * R + GAP; // rest length, m
constexpr double DT = 1e-7;       // s (below the Rayleigh step of 1 mm ice, 1.7e-6 s)
constexpr double EB = 1.8e8;      // bond Young modulus, Pa: kn = Eb / L = 8.57e10 N/m^3 (the paper's 9e10)
constexpr double STRENGTH = 2e6;  // Pa (Table 1)
constexpr double NEVER = 1e15;    // a strength that is not reached

firn::BondParameters pair_bond(double normal_strength, double shear_strength) {
  firn::BondParameters b;
  b.radius_ratio = 0.5;
  b.young = EB;
  b.normal_strength = normal_strength;
  b.shear_strength = shear_strength;
  return b;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

/// The pair's distance from the rest length.
double elongation(const firn::ParticleStore& p) { return (p.position[0] - p.position[1]).norm() - L; }

}  // namespace

// ---------------------------------------------------------------------------------------------
// 1. Tension and compression
// ---------------------------------------------------------------------------------------------

TEST_CASE("bonded pair in tension: F = kn A dL until it breaks at the normal strength", "[bond]") {
  BondedPair pair = bonded_pair(R, GAP, pair_bond(STRENGTH, NEVER), DT);
  firn::Simulation& sim = *pair.sim;
  auto& p = sim.particles();
  const auto& s = sim.bonds();
  REQUIRE(s.size() == 1);
  REQUIRE(s.first[0] == 0);
  const BondSection sec = bond_section(s, 0);
  const double kn = EB / L;
  REQUIRE(s.rest_length[0] == Approx(L).epsilon(1e-14));
  REQUIRE(s.kn[0] == Approx(kn).epsilon(1e-14));       // Eb / L, not Eb / 2R (5 % apart)
  REQUIRE(sec.radius == Approx(0.5 * R).epsilon(1e-14));
  REQUIRE(s.ks[0] == Approx(kn / 2.6).epsilon(1e-14));  // kn / (2 (1 + 0.3))

  const double v = 0.4;                     // m/s, particle 0 moves away along +x
  const double dl_c = STRENGTH / kn;        // elongation at which sigma = kn dL reaches the strength
  const double t_c = dl_c / v;              // the motion starts with the first step, at t = 0
  double worst = 0, worst_particle = 0, dl_break = -1;
  int steps = 0;
  while (steps < 2000) {
    drive(p, 0, Vec3(v, 0, 0), Vec3::Zero(), DT);
    sim.step();
    ++steps;
    const double dl = elongation(p);
    if (s.broken[0]) {
      dl_break = dl;
      break;
    }
    const double expected = kn * sec.area * dl;  // = Eb A dL / L, tension
    worst = std::max(worst, rel(-s.normal_force[0], expected));
    worst_particle = std::max({worst_particle, (p.force[0] - Vec3(-expected, 0, 0)).norm() / expected,
                               (p.force[1] - Vec3(expected, 0, 0)).norm() / expected});
    REQUIRE(s.shear_force[0].norm() == 0.0);
    REQUIRE(p.torque[0].norm() <= 1e-12 * expected * R);
  }
  std::cout << "tension: worst |F - kn A dL| / F = " << worst << " (particles " << worst_particle << "), broke at step "
            << steps << ", dL = " << dl_break << " m vs strength / kn = " << dl_c << " m, t = " << s.break_time[0]
            << " s vs " << t_c << " s\n";
  CHECK(worst < 1e-9);
  CHECK(worst_particle < 1e-9);
  REQUIRE(s.broken[0] == 1);
  // It breaks in the step in which sigma first reaches the strength.
  CHECK(dl_break >= dl_c * (1 - 1e-12));
  CHECK(dl_break < dl_c + v * DT);
  CHECK(s.break_time[0] >= t_c * (1 - 1e-12));
  CHECK(s.break_time[0] < t_c + DT);
  CHECK(s.stress_ratio[0] >= 1.0);
  CHECK(s.stress_ratio[0] < 1.0 + v * DT / dl_c);
  CHECK(sim.stats().bonds_broken == 1);
  CHECK(s.intact() == 0);
  CHECK(sim.intact_bond_count() == std::vector<int>{0, 0});
  // Broken: no force however far it is pulled (and the spheres do not touch).
  for (int k = 0; k < 100; ++k) {
    drive(p, 0, Vec3(v, 0, 0), Vec3::Zero(), DT);
    sim.step();
    REQUIRE(p.force[0].norm() == 0.0);
    REQUIRE(p.force[1].norm() == 0.0);
    REQUIRE(p.torque[0].norm() == 0.0);
    REQUIRE(p.torque[1].norm() == 0.0);
  }
  CHECK(sim.stats().bonds_broken == 1);
}

TEST_CASE("relaxation_time: a bond's loads fade as a Maxwell element's, exp(-t / T), and saturate at kn A v T",
          "[bond]") {
  // Pulled apart at v, a Maxwell bond (spring kn A, relaxation time T) carries
  // F = kn A v T (1 - exp(-t / T)) in the limit of small steps; held still, its load fades
  // as exp(-t / T). Per step the law keeps exp(-dt / T) of the load and adds kn A v dt,
  // so after k steps F = kn A v dt (1 - q^k) / (1 - q), q = exp(-dt / T): that is checked
  // to rounding, and the continuous limit to dt / T (0.5 %). Elastic (T = 0) it is kn A v t.
  const double T = 2e-5, v = 0.01;
  auto pair = bonded_pair(R, 0.0, pair_bond(NEVER, NEVER), DT, firn::Options{{"relaxation_time", T}});
  auto& p = pair.sim->particles();
  const auto& s = pair.sim->bonds();
  const double kn_a = s.kn[0] * bond_section(s, 0).area, q = std::exp(-DT / T);
  const int pulled = static_cast<int>(std::lround(3 * T / DT));  // three relaxation times
  for (int k = 0; k < pulled; ++k) {
    drive(p, 0, Vec3(v, 0, 0), Vec3::Zero(), DT);
    pair.sim->step();
  }
  const double discrete = kn_a * v * DT * (1 - std::pow(q, pulled)) / (1 - q);
  const double maxwell = kn_a * v * T * (1 - std::exp(-pulled * DT / T));
  std::cout << "relaxation: after 3 T pulled -Fn = " << -s.normal_force[0] << " N, discrete " << discrete
            << " N, Maxwell " << maxwell << " N, elastic kn A v t = " << kn_a * v * pulled * DT << " N\n";
  CHECK(-s.normal_force[0] == Approx(discrete).epsilon(1e-9));
  CHECK(-s.normal_force[0] == Approx(maxwell).epsilon(DT / T));
  const double held_from = s.normal_force[0];
  const int held = static_cast<int>(std::lround(T / DT));  // one relaxation time, at rest
  for (int k = 0; k < held; ++k) {
    drive(p, 0, Vec3::Zero(), Vec3::Zero(), DT);
    pair.sim->step();
  }
  CHECK(s.normal_force[0] / held_from == Approx(std::exp(-1.0)).epsilon(1e-6));
  SECTION("a bond law with a negative relaxation time is refused") {
    CHECK_THROWS_WITH(make_bond_law(firn::Options{{"relaxation_time", -1.0}}), Catch::Contains("relaxation_time"));
  }
}

TEST_CASE("bonded pair in compression breaks only with compression_breaks = true", "[bond]") {
  const double kn = EB / L;
  const double dl_c = STRENGTH / kn;  // 2.3e-5 m; 1.5 x that (3.5e-5 m) stays inside the 1e-4 m gap
  const double v = 0.4;
  const int steps_to_1_5 = static_cast<int>(std::ceil(1.5 * dl_c / (v * DT)));

  SECTION("compression_breaks = false (default): the bond carries 1.5 x the strength in compression") {
    BondedPair pair = bonded_pair(R, GAP, pair_bond(STRENGTH, NEVER), DT);
    firn::Simulation& sim = *pair.sim;
    auto& p = sim.particles();
    const auto& s = sim.bonds();
    const double area = bond_section(s, 0).area;
    double worst = 0;
    for (int k = 0; k < steps_to_1_5; ++k) {
      drive(p, 0, Vec3(-v, 0, 0), Vec3::Zero(), DT);
      sim.step();
      const double expected = -kn * area * elongation(p);  // > 0: compression
      worst = std::max(worst, rel(s.normal_force[0], expected));
    }
    const double sigma = s.normal_force[0] / area;
    std::cout << "compression (no break): sigma = " << sigma << " Pa = " << sigma / STRENGTH
              << " x strength, worst rel. error " << worst << "\n";
    CHECK(s.broken[0] == 0);
    CHECK(sigma > 1.49 * STRENGTH);
    CHECK(worst < 1e-9);
    CHECK(sim.stats().pairs_touching == 0);
    CHECK(p.force[0].x() == Approx(s.normal_force[0]).epsilon(1e-12));  // pushes particle 0 back to +x
  }

  SECTION("compression_breaks = true: breaks when |Fn| / A reaches the strength") {
    BondedPair pair = bonded_pair(R, GAP, pair_bond(STRENGTH, NEVER), DT, firn::Options{{"compression_breaks", true}});
    firn::Simulation& sim = *pair.sim;
    auto& p = sim.particles();
    const auto& s = sim.bonds();
    double dl_break = 0;
    int steps = 0;
    for (; steps < steps_to_1_5 && !s.broken[0]; ++steps) {
      drive(p, 0, Vec3(-v, 0, 0), Vec3::Zero(), DT);
      sim.step();
      dl_break = -elongation(p);
    }
    std::cout << "compression (breaks): broke at step " << steps << ", shortening " << dl_break << " m vs "
              << dl_c << " m, t = " << s.break_time[0] << " s vs " << dl_c / v << " s\n";
    REQUIRE(s.broken[0] == 1);
    CHECK(dl_break >= dl_c * (1 - 1e-12));
    CHECK(dl_break < dl_c + v * DT);
    CHECK(s.break_time[0] >= dl_c / v * (1 - 1e-12));
    CHECK(s.break_time[0] < dl_c / v + DT);
    drive(p, 0, Vec3(-v, 0, 0), Vec3::Zero(), DT);
    sim.step();
    CHECK(p.force[0].norm() == 0.0);
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Shear
// ---------------------------------------------------------------------------------------------

TEST_CASE("bonded pair in shear: |Fs| = ks A dUs, torques balance the force couple, breaks at the shear strength",
          "[bond]") {
  const double kn = EB / L, ks = kn / 2.6;

  SECTION("both spheres turned alike: a pure shear of the bond faces, dUs = (a_i + a_j) w t = L w t") {
    // Both spheres spin with w about z while their centres stay put: the bond's face on
    // sphere 0 (at -L/2 x from its centre) moves by -L/2 w t y, the face on sphere 1 by
    // +L/2 w t y, so the faces shear by dUs = L w t with the normal fixed and no relative
    // rotation: no normal force, bending or twist, and an exact linear answer.
    BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, STRENGTH), DT);
    firn::Simulation& sim = *pair.sim;
    auto& p = sim.particles();
    const auto& s = sim.bonds();
    const BondSection sec = bond_section(s, 0);
    const double w = 500.0;                  // rad/s
    const double dus_c = STRENGTH / ks;      // tau = |Fs| / A = ks dUs reaches the strength
    double worst = 0, worst_balance = 0, dus_break = -1;
    int steps = 0;
    while (steps < 2000) {
      drive(p, 0, Vec3::Zero(), Vec3(0, 0, w), DT);
      drive(p, 1, Vec3::Zero(), Vec3(0, 0, w), DT);
      sim.step();
      ++steps;
      const double dus = L * w * steps * DT;
      if (s.broken[0]) {
        dus_break = dus;
        break;
      }
      const double expected = ks * sec.area * dus;
      // On sphere 0 along +y: its face was carried to -y, the bond pulls it back.
      worst = std::max(worst, (s.shear_force[0] - Vec3(0, expected, 0)).norm() / expected);
      REQUIRE(s.normal_force[0] == 0.0);
      REQUIRE(s.bend_moment[0].norm() == 0.0);
      REQUIRE(s.twist_moment[0] == 0.0);
      // Torques on the spheres: the shear force at the contact point, lever a = L/2 each.
      const Vec3 couple = (p.position[0] - p.position[1]).cross(p.force[0]);  // moment of the force pair
      worst_balance = std::max(worst_balance, (p.torque[0] + p.torque[1] + couple).norm() / couple.norm());
      worst_balance = std::max(worst_balance, (p.torque[0] - Vec3(0, 0, -0.5 * L * expected)).norm() / couple.norm());
    }
    std::cout << "shear (faces): worst |Fs - ks A dUs| / Fs = " << worst << ", torque balance " << worst_balance
              << ", broke at step " << steps << " dUs = " << dus_break << " m vs strength / ks = " << dus_c << " m\n";
    CHECK(worst < 1e-9);
    CHECK(worst_balance < 1e-12);
    REQUIRE(s.broken[0] == 1);
    CHECK(dus_break >= dus_c * (1 - 1e-12));
    CHECK(dus_break < dus_c + L * w * DT);
    CHECK(s.break_time[0] >= dus_c / (L * w) * (1 - 1e-12));
    CHECK(s.break_time[0] < dus_c / (L * w) + DT);
  }

  SECTION("a small transverse displacement of one sphere") {
    // Sphere 0 moves along y by dUs up to 1e-3 L, neither sphere turns. The bond axis
    // turns by dUs / L; to first order |Fs| = ks A dUs (exactly ks A L asinh(dUs / L) for
    // the rotating frame: 1.7e-7 below at the end), the normal force is second order
    // (kn A dUs^2 / 2L) and the sphere torques balance the couple of the force pair.
    BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, STRENGTH), DT);
    firn::Simulation& sim = *pair.sim;
    auto& p = sim.particles();
    const auto& s = sim.bonds();
    const BondSection sec = bond_section(s, 0);
    const double v = 0.021;  // m/s: 1000 steps give dUs = 2.1e-6 m = 1e-3 L
    double worst = 0, worst_balance = 0, worst_total = 0;
    for (int k = 1; k <= 1000; ++k) {
      drive(p, 0, Vec3(0, v, 0), Vec3::Zero(), DT);
      sim.step();
      const double dus = p.position[0].y();
      const double expected = ks * sec.area * dus;
      const Vec3 n = (p.position[0] - p.position[1]).normalized();
      const Vec3 t = Vec3(0, 0, 1).cross(n);  // in the plane, perpendicular to the bond
      worst = std::max(worst, (s.shear_force[0] + expected * t).norm() / expected);
      const Vec3 couple = (p.position[0] - p.position[1]).cross(p.force[0]);
      worst_balance = std::max(worst_balance, (p.torque[0] + p.torque[1] + couple).norm() / couple.norm());
      const Vec3 c = 0.5 * (p.position[0] + p.position[1]);
      const firn_test::Resultant res = resultant(p, c);
      worst_total = std::max(worst_total, res.torque.norm() / res.torque_scale);
    }
    const double dus = p.position[0].y();
    std::cout << "shear (displacement): worst |Fs - ks A dUs| / Fs = " << worst << ", torque balance " << worst_balance
              << ", total torque about the centre / scale " << worst_total << ", Fn = " << s.normal_force[0]
              << " N vs -kn A dUs^2/2L = " << -kn * sec.area * dus * dus / (2 * L) << " N\n";
    CHECK(worst < 1e-5);
    CHECK(worst_balance < 1e-12);
    CHECK(worst_total < 1e-12);
    CHECK(s.normal_force[0] == Approx(-kn * sec.area * dus * dus / (2 * L)).epsilon(1e-2));
  }
}

// ---------------------------------------------------------------------------------------------
// 3. Twist, 4. Bending
// ---------------------------------------------------------------------------------------------

TEST_CASE("bonded pair in twist: Mt = ks J theta, breaks when |Mt| Rb / J reaches the shear strength", "[bond]") {
  const double ks = EB / L / 2.6;
  BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, STRENGTH), DT);
  firn::Simulation& sim = *pair.sim;
  auto& p = sim.particles();
  const auto& s = sim.bonds();
  const BondSection sec = bond_section(s, 0);
  const double w = 2000.0;  // rad/s, sphere 0 about +x (the bond axis)
  const double theta_c = STRENGTH / (ks * sec.radius);  // tau = ks J theta Rb / J
  double worst = 0, theta_break = -1;
  int steps = 0;
  while (steps < 3000) {
    drive(p, 0, Vec3::Zero(), Vec3(w, 0, 0), DT);
    sim.step();
    ++steps;
    const double theta = w * steps * DT;
    if (s.broken[0]) {
      theta_break = theta;
      break;
    }
    const double expected = ks * sec.polar * theta;
    worst = std::max(worst, rel(-s.twist_moment[0], expected));  // resists the turn
    worst = std::max(worst, (p.torque[0] - Vec3(-expected, 0, 0)).norm() / expected);
    worst = std::max(worst, (p.torque[1] - Vec3(expected, 0, 0)).norm() / expected);
    REQUIRE(s.shear_force[0].norm() == 0.0);
    REQUIRE(s.bend_moment[0].norm() == 0.0);
    REQUIRE(p.force[0].norm() == 0.0);
  }
  std::cout << "twist: worst |Mt - ks J theta| / Mt = " << worst << ", broke at step " << steps << " theta = " << theta_break
            << " vs strength / (ks Rb) = " << theta_c << "\n";
  CHECK(worst < 1e-9);
  REQUIRE(s.broken[0] == 1);
  CHECK(theta_break >= theta_c * (1 - 1e-12));
  CHECK(theta_break < theta_c + w * DT);
  CHECK(s.break_time[0] < theta_c / w + DT);
  CHECK(s.break_time[0] >= theta_c / w * (1 - 1e-12));
}

TEST_CASE("bonded pair in bending: |Mb| = kn I theta, breaks when |Mb| Rb / I reaches the normal strength", "[bond]") {
  const double kn = EB / L;
  BondedPair pair = bonded_pair(R, GAP, pair_bond(STRENGTH, NEVER), DT);
  firn::Simulation& sim = *pair.sim;
  auto& p = sim.particles();
  const auto& s = sim.bonds();
  const BondSection sec = bond_section(s, 0);
  // The spheres turn in opposite senses about a transverse axis: relative rotation
  // theta = 2 w t, and (equal radii) the bond faces do not shear.
  const Vec3 axis(0, 0.6, 0.8);
  const double w = 400.0;
  const double theta_c = STRENGTH / (kn * sec.radius);  // sigma = kn I theta Rb / I
  double worst = 0, theta_break = -1;
  int steps = 0;
  while (steps < 3000) {
    drive(p, 0, Vec3::Zero(), w * axis, DT);
    drive(p, 1, Vec3::Zero(), -w * axis, DT);
    sim.step();
    ++steps;
    const double theta = 2 * w * steps * DT;
    if (s.broken[0]) {
      theta_break = theta;
      break;
    }
    const double expected = kn * sec.inertia * theta;
    worst = std::max(worst, (s.bend_moment[0] + expected * axis).norm() / expected);
    worst = std::max(worst, (p.torque[0] + expected * axis).norm() / expected);
    worst = std::max(worst, (p.torque[1] - expected * axis).norm() / expected);
    REQUIRE(s.shear_force[0].norm() == 0.0);
    REQUIRE(s.normal_force[0] == 0.0);
    REQUIRE(s.twist_moment[0] == 0.0);
  }
  std::cout << "bend: worst |Mb - kn I theta| / Mb = " << worst << ", broke at step " << steps << " theta = " << theta_break
            << " vs strength / (kn Rb) = " << theta_c << "\n";
  CHECK(worst < 1e-9);
  REQUIRE(s.broken[0] == 1);
  CHECK(theta_break >= theta_c * (1 - 1e-12));
  CHECK(theta_break < theta_c + 2 * w * DT);
  CHECK(s.break_time[0] >= theta_c / (2 * w) * (1 - 1e-12));
  CHECK(s.break_time[0] < theta_c / (2 * w) + DT);
}

// ---------------------------------------------------------------------------------------------
// 5. Objectivity: a pair spinning as a rigid body
// ---------------------------------------------------------------------------------------------

namespace {

/// Loads the pair in every mode (tension 0.2 %, shear in two directions, bending, twist;
/// all far below the strength) by imposed motions of 200 steps each, then stops it.
void preload(BondedPair& pair) {
  auto& p = pair.sim->particles();
  auto run = [&](const Vec3& v0, const Vec3& w0, const Vec3& v1, const Vec3& w1) {
    for (int k = 0; k < 200; ++k) {
      drive(p, 0, v0, w0, DT);
      drive(p, 1, v1, w1, DT);
      pair.sim->step();
    }
  };
  const Vec3 o = Vec3::Zero();
  run(Vec3(0.2, 0, 0), o, o, o);                          // tension, dL = 4e-6 m
  run(o, Vec3(0, 0, 200), o, Vec3(0, 0, 200));            // shear along y
  run(o, Vec3(0, -100, 0), o, Vec3(0, -100, 0));          // shear along z
  run(o, Vec3(0, 70, 70), o, Vec3(0, -70, -70));          // bending
  run(o, Vec3(200, 0, 0), o, o);                          // twist
  for (std::size_t i = 0; i < 2; ++i) p.velocity[i] = p.angular_velocity[i] = Vec3::Zero();
}

struct SpinResult {
  double force = 0, moment = 0;           // largest |F|, |M| (unloaded pair)
  double fn = 0, mt = 0, fs = 0, mb = 0;  // largest relative change of Fn, Mt, and of Fs, Mb in the body frame
};

/// Spins the pair as a rigid body about its centre with angular velocity `omega` (both
/// spheres orbit the centre, v = omega x r, and spin with omega) for `turns` turns;
/// positions are set exactly on the circle every step.
SpinResult spin(BondedPair& pair, const Vec3& omega, double turns) {
  firn::Simulation& sim = *pair.sim;
  auto& p = sim.particles();
  const auto& s = sim.bonds();
  const Vec3 c = 0.5 * (p.position[0] + p.position[1]);
  const Vec3 r0[2] = {p.position[0] - c, p.position[1] - c};
  const double fn0 = s.normal_force[0], mt0 = s.twist_moment[0];
  const Vec3 fs0 = s.shear_force[0], mb0 = s.bend_moment[0];
  const double rate = omega.norm();
  const long steps = std::lround(turns * 2 * firn::pi / (rate * DT));
  SpinResult out;
  for (long k = 1; k <= steps; ++k) {
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(rate * k * DT, omega / rate).toRotationMatrix();
    for (std::size_t i = 0; i < 2; ++i) {
      p.position[i] = c + rot * r0[i];
      p.velocity[i] = omega.cross(p.position[i] - c);
      p.angular_velocity[i] = omega;
    }
    sim.step();
    REQUIRE(s.broken[0] == 0);
    out.force = std::max({out.force, std::abs(s.normal_force[0]), s.shear_force[0].norm()});
    out.moment = std::max({out.moment, std::abs(s.twist_moment[0]), s.bend_moment[0].norm()});
    if (fn0 != 0) out.fn = std::max(out.fn, rel(s.normal_force[0], fn0));
    if (mt0 != 0) out.mt = std::max(out.mt, rel(s.twist_moment[0], mt0));
    if (fs0.norm() > 0) out.fs = std::max(out.fs, (rot.transpose() * s.shear_force[0] - fs0).norm() / fs0.norm());
    if (mb0.norm() > 0) out.mb = std::max(out.mb, (rot.transpose() * s.bend_moment[0] - mb0).norm() / mb0.norm());
  }
  return out;
}

}  // namespace

TEST_CASE("a bonded pair spinning as a rigid body stays unloaded", "[bond][objectivity]") {
  BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, NEVER), DT);
  const auto& s = pair.sim->bonds();
  const BondSection sec = bond_section(s, 0);
  // Scale: what a 1 % strain gives (force kn A 0.01 L, moment that force x Rb).
  const double f1 = s.kn[0] * sec.area * 0.01 * L, m1 = f1 * sec.radius;
  const Vec3 omega = 2000.0 * Vec3(0.3, -0.5, 0.8).normalized();  // 2e-4 rad per step, a general axis
  const SpinResult r = spin(pair, omega, 1.0);
  std::cout << "rigid spin, unloaded: max |F| = " << r.force / f1 << " x (1 % strain force), max |M| = " << r.moment / m1
            << " x\n";
  CHECK(r.force < 1e-9 * f1);
  CHECK(r.moment < 1e-9 * m1);
}

TEST_CASE("a loaded bonded pair spinning about a transverse axis keeps its loads in the body frame",
          "[bond][objectivity]") {
  // The bond frame turns with the normal (the history vectors are turned into the new
  // tangent plane, keeping their length). That is exact for the normal force and the
  // twist; the direction of Fs and Mb drifts by O(alpha) per radian turned, alpha the
  // turn per step (here 5e-4 rad: expected drift below alpha/4 x 2 pi = 8e-4 after a turn).
  BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, NEVER), DT);
  preload(pair);
  const auto& s = pair.sim->bonds();
  REQUIRE(s.normal_force[0] < 0);
  REQUIRE(s.shear_force[0].norm() > 0);
  REQUIRE(s.bend_moment[0].norm() > 0);
  REQUIRE(s.twist_moment[0] != 0);
  const double rate = 5000.0, alpha = rate * DT;
  const double drift = 0.25 * alpha * 2 * firn::pi;  // the bound on the direction drift after one turn
  const SpinResult r = spin(pair, Vec3(0, 0, rate), 1.0);
  std::cout << "rigid spin about z, loaded: rel. change Fn " << r.fn << ", Mt " << r.mt << ", Fs (body frame) " << r.fs
            << ", Mb (body frame) " << r.mb << " (bound alpha 2 pi / 4 = " << drift << ")\n";
  CHECK(r.fn < 1e-9);
  CHECK(r.mt < 1e-9);
  CHECK(r.fs < 1.1 * drift);
  CHECK(r.mb < 1.1 * drift);
}

TEST_CASE("a loaded bonded pair spinning about its own axis keeps its loads in the body frame",
          "[bond][objectivity]") {
  // Spinning about the bond axis (or any axis with a component along it) turns the
  // spheres, and with them the bond, about the normal: the shear force and the bending
  // moment must turn along (Potyondy & Cundall 2004 and PFC turn them by the mean spin
  // about the normal, (w_i + w_j) . n / 2 dt, each step). Projecting them into the new
  // tangent plane does not see this turn, because the normal does not change.
  for (const Vec3& omega : std::vector<Vec3>{Vec3(2000.0, 0, 0), Vec3(Vec3(0.5, 0.5, 0.7071).normalized() * 2000.0)}) {
    BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, NEVER), DT);
    preload(pair);
    const SpinResult r = spin(pair, omega, 0.25);
    std::cout << "rigid spin about (" << omega.transpose() / omega.norm() << "), loaded, quarter turn: rel. change Fn "
              << r.fn << ", Mt " << r.mt << ", Fs (body frame) " << r.fs << ", Mb (body frame) " << r.mb << "\n";
    CHECK(r.fn < 1e-9);
    CHECK(r.mt < 1e-9);
    CHECK(r.fs < 1e-3);
    CHECK(r.mb < 1e-3);
  }
}

TEST_CASE("a loaded bonded pair spinning by more than 1e-3 rad a step keeps its loads in the body frame",
          "[bond][objectivity]") {
  // 2e4 rad/s about the bond axis: 2e-3 rad a step, past the Taylor series' range, so the bond
  // law takes its out-of-line batch with libm's cos and sin (parallel_bond's update_spinning).
  const Vec3 omega(2e4, 0, 0);
  BondedPair pair = bonded_pair(R, GAP, pair_bond(NEVER, NEVER), DT);
  preload(pair);
  const SpinResult r = spin(pair, omega, 0.25);
  std::cout << "rigid spin about x at 2e-3 rad a step, loaded, quarter turn: rel. change Fn " << r.fn << ", Mt "
            << r.mt << ", Fs (body frame) " << r.fs << ", Mb (body frame) " << r.mb << "\n";
  CHECK(r.fn < 1e-9);
  CHECK(r.mt < 1e-9);
  CHECK(r.fs < 1e-3);
  CHECK(r.mb < 1e-3);
}

// ---------------------------------------------------------------------------------------------
// 6. Cantilever chain against Euler-Bernoulli
// ---------------------------------------------------------------------------------------------

TEST_CASE("a bonded chain under its own weight bends like an Euler-Bernoulli cantilever", "[bond][beam]") {
  // n + 1 spheres of radius R on the x axis, centres L = 2R + gap apart, sphere 0 fixed
  // (no translation, no rotation), gravity along -z: each free sphere k = 1..n is a point
  // load P = m g at x_k = k L of a cantilever of length n L clamped at x = 0.
  //
  // How the chain relates to the beam. Bond k (between spheres k-1 and k) has its
  // springs at its contact point, the middle of the segment, x = (k - 1/2) L. By statics
  // it carries the shear force V_k = (n - k + 1) P and the beam's bending moment there,
  // M_k = sum_{m>=k} P (m - k + 1/2) L. Its bending spring turns the segment by
  // M_k / (kn I) = M_k L / (Eb I): the slope is the midpoint-rule integral of M / (Eb I),
  // as in the continuous beam. Its shear spring adds V_k / (ks A) to the deflection
  // across the segment, i.e. a Timoshenko beam with shear stiffness ks A L = G A
  // (G = Eb / 2(1+nu), shear coefficient 1). So the chain is the Euler-Bernoulli beam
  // plus (1) shear deflection, of relative size about (Eb/G)(Rb/l)^2 = 2.6 (Rb/l)^2 for
  // this load, 0.3 % here, and (2) the quadrature error of the midpoint/trapezoid rules,
  // O(1/n^2). The test compares the tip deflection with Euler-Bernoulli (tolerance 5 %)
  // and with that discrete sum (tolerance 0.2 %), whose difference is the size of (1)+(2).
  const int n = 15;
  const double r = 1e-3, gap = 0.05e-3, len = 2 * r + gap, g = 9.81;
  firn::BondParameters bp;
  bp.radius_ratio = 1.0;
  bp.young = 1e8;  // Pa; soft enough for a short run, the deflection stays ~1e-3 of the length
  bp.normal_strength = bp.shear_strength = NEVER;
  const firn::Material m = ice(0.2, 0.3, 0.0, 1e7);  // soft ice: its Rayleigh step is above the bond step
  const double dt = 2e-6;
  auto cfg = config(dt, Vec3(0, 0, -g));
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(m);
  auto& p = sim->particles();
  for (int k = 0; k <= n; ++k) p.add(Vec3(k * len, 0, 0), r, m.density, mat);
  sim->set_bond_law(make_bond_law());
  REQUIRE(sim->add_bonds([&] {
    std::vector<Index> all(n + 1);
    for (int k = 0; k <= n; ++k) all[k] = k;
    return all;
  }(), 1.01 * len, bp) == static_cast<std::size_t>(n));
  const std::size_t root = index_of(p, 0);
  p.flags[root] |= firn::ParticleStore::fixed;
  sim->prepare();
  const auto tsr = sim->time_step_report();
  REQUIRE(tsr.fraction() < 0.6);

  const double mass = sphere_mass(r, m.density), load = mass * g;
  const double rb = r, ei = bp.young * 0.25 * firn::pi * std::pow(rb, 4);
  const double area = firn::pi * rb * rb, kn = bp.young / len, ks = kn / 2.6;
  const double l = n * len;
  // Euler-Bernoulli: point loads P at x_k, tip deflection sum P x_k^2 (3 l - x_k) / (6 E I).
  double eb = 0;
  for (int k = 1; k <= n; ++k) eb += load * std::pow(k * len, 2) * (3 * l - k * len) / (6 * ei);
  // The discrete chain (see above).
  double slope = 0, defl = 0;
  for (int k = 1; k <= n; ++k) {
    const double v = (n - k + 1) * load;
    double mk = 0;
    for (int q = k; q <= n; ++q) mk += load * (q - k + 0.5) * len;
    const double slope_new = slope + mk / (kn * 0.25 * firn::pi * std::pow(rb, 4));
    defl += 0.5 * len * (slope + slope_new) + v / (ks * area);
    slope = slope_new;
  }
  const double chain = defl;
  const double udl = load / len * std::pow(l, 4) / (8 * ei);  // q l^4 / 8EI, for the record only

  // Damp every mode with mass-proportional damping, applied here to the velocities
  // (c = 2 zeta w1, zeta ~ 1 for the first bending mode; the statics do not depend on it).
  const double w1 = 1.875 * 1.875 * std::sqrt(ei / (mass / len * std::pow(l, 4)));
  const double decay = std::exp(-2.0 * w1 * dt);
  const long steps = std::lround(25.0 / w1 / dt);  // e^-25-ish of the first mode's amplitude
  double tip_prev = 0;
  for (long k = 0; k < steps; ++k) {
    sim->step();
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.velocity[i] *= decay;
      p.angular_velocity[i] *= decay;
    }
    if (k == steps - 1000) tip_prev = -p.position[index_of(p, n)].z();
  }
  const double tip = -p.position[index_of(p, n)].z();
  const auto& s = sim->bonds();
  // The root bond: shear force n P, moment sum P (m - 1/2) L.
  std::size_t b0 = 0;
  while (!(p.id[s.first[b0]] + p.id[s.second[b0]] == 1)) ++b0;
  double m_root = 0;
  for (int q = 1; q <= n; ++q) m_root += load * (q - 0.5) * len;
  std::cout << "cantilever (" << n << " bonds, " << steps << " steps, dt/critical " << tsr.fraction() << "): tip deflection "
            << tip << " m, Euler-Bernoulli " << eb << " m (" << (tip / eb - 1) * 100 << " %), discrete chain " << chain
            << " m (" << (tip / chain - 1) * 100 << " %), q l^4/8EI " << udl << " m; deflection / length " << tip / l
            << "; root bond shear " << s.shear_force[b0].norm() / (n * load) << " x nP, moment "
            << s.bend_moment[b0].norm() / m_root << " x statics; drift over the last 1000 steps " << (tip - tip_prev) / tip
            << "\n";
  CHECK(std::abs(tip - tip_prev) < 1e-5 * tip);  // at rest
  CHECK(tip == Approx(eb).epsilon(0.05));
  CHECK(tip == Approx(chain).epsilon(0.002));
  CHECK(s.shear_force[b0].norm() == Approx(n * load).epsilon(1e-3));
  CHECK(s.bend_moment[b0].norm() == Approx(m_root).epsilon(1e-3));
  CHECK(s.intact() == static_cast<std::size_t>(n));
}

// ---------------------------------------------------------------------------------------------
// 7. Newton's third law and thread independence on a bonded packing
// ---------------------------------------------------------------------------------------------

namespace {

struct PackingState {
  std::map<std::int64_t, Vec3> force, torque, position;
  firn_test::Resultant total;
  std::size_t bonds = 0, touching = 0, sorts = 0, rebuilds = 0;
  int most_bonds = 0;  // on one particle
  double bond_force_scale = 0;
  int threads = 0;
};

/// 6 x 6 x 6 jittered ice spheres (r 0.46-0.49 mm on a 1 mm lattice), bonded closer
/// than 1.1 x the mean diameter, free, given random velocities and spins (relative
/// displacements ~2e-4 of the spacing and turns ~2e-3 rad in the 50 steps) and stepped
/// 50 steps. `sort_every` and `skin` control the re-sorting (which renumbers the bonds).
std::unique_ptr<firn::Simulation> make_bonded_packing(firn::SimulationConfig cfg, const firn::BondParameters& bp,
                                                      std::size_t* bonds = nullptr) {
  auto sim = make_simulation("hertz_mindlin", cfg);
  const firn::Material m = ice();
  const Index mat = sim->materials().add(m);
  auto& p = sim->particles();
  const double s0 = 1e-3, rmin = 0.46e-3, rmax = 0.49e-3;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (const auto& [x, r] : jittered_lattice(6, 6, 6, Vec3(-3e-3, -3e-3, -3e-3), s0, rmin, rmax, 99)) {
    const Vec3 v(gauss(rng), gauss(rng), gauss(rng)), w(gauss(rng), gauss(rng), gauss(rng));
    p.add(x, r, m.density, mat, 0.02 * v, 200.0 * w);
  }
  std::vector<Index> all(p.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Index>(i);
  sim->set_bond_law(make_bond_law());
  const std::size_t made = sim->add_bonds(all, 1.1 * (rmin + rmax), bp);
  if (bonds) *bonds = made;
  return sim;
}

PackingState bonded_packing(int threads, int sort_every, double skin) {
  auto cfg = config(2e-7, Vec3::Zero(), threads);
  cfg.sort_every = sort_every;
  cfg.skin = skin;
  firn::BondParameters bp;
  bp.radius_ratio = 0.5;
  bp.normal_strength = bp.shear_strength = NEVER;
  PackingState out;
  auto sim = make_bonded_packing(cfg, bp, &out.bonds);
  auto& p = sim->particles();
  for (int c : sim->intact_bond_count()) out.most_bonds = std::max(out.most_bonds, c);
  sim->run_steps(50);
  const auto& s = sim->bonds();
  for (std::size_t b = 0; b < s.size(); ++b) out.bond_force_scale += std::abs(s.normal_force[b]) + s.shear_force[b].norm();
  for (std::size_t i = 0; i < p.size(); ++i) {
    out.force[p.id[i]] = p.force[i];
    out.torque[p.id[i]] = p.torque[i];
    out.position[p.id[i]] = p.position[i];
  }
  out.total = resultant(p);
  out.touching = sim->stats().pairs_touching;
  out.sorts = sim->stats().sorts;
  out.rebuilds = sim->stats().rebuilds;
  out.threads = sim->threads();
  return out;
}

}  // namespace

TEST_CASE("bond forces on a bonded packing obey Newton's third law and do not depend on the thread count",
          "[bond][parallel]") {
#ifdef _OPENMP
  const int saved = omp_get_max_threads();
#endif
  const PackingState one = bonded_packing(1, 20, 0.0);
  const PackingState two = bonded_packing(2, 20, 0.0);
#ifdef _OPENMP
  omp_set_num_threads(saved);
#endif
  std::cout << "packing: " << one.bonds << " bonds on 216 spheres (up to " << one.most_bonds << " on one), " << one.touching << " contacts; |sum F| / sum |F| = "
            << one.total.force.norm() / one.total.force_scale << " (1 thread), "
            << two.total.force.norm() / two.total.force_scale << " (2 threads); |sum torque about 0| / scale = "
            << one.total.torque.norm() / one.total.torque_scale << ", "
            << two.total.torque.norm() / two.total.torque_scale << "\n";
  REQUIRE(one.bonds > 400);  // a connected network, ~4-5 bonds per sphere
  REQUIRE(one.most_bonds >= 4);
  REQUIRE(one.touching == 0);  // the bond forces alone
  REQUIRE(one.bond_force_scale > 0);
  CHECK(one.total.force.norm() < 1e-12 * one.total.force_scale);
  CHECK(one.total.torque.norm() < 1e-12 * one.total.torque_scale);
  CHECK(two.total.force.norm() < 1e-12 * two.total.force_scale);
  CHECK(two.total.torque.norm() < 1e-12 * two.total.torque_scale);
#ifdef _OPENMP
  CHECK(one.threads == 1);
  CHECK(two.threads == 2);
#endif
  // Same per-particle forces and torques, bit for bit.
  std::size_t differ = 0;
  for (const auto& [id, f] : one.force)
    if (two.force.at(id) != f || two.torque.at(id) != one.torque.at(id) || two.position.at(id) != one.position.at(id))
      ++differ;
  CHECK(differ == 0);
}

TEST_CASE("re-sorting the particles (renumbering the bonds) does not change the bond forces", "[bond]") {
  // The same run without sorting and with a re-sort at every list build (a tiny skin
  // makes the list rebuild often): bonds whose particles swap order flip their shear
  // force and bending moment; the forces by particle identity must agree to rounding.
  const PackingState plain = bonded_packing(1, 0, 0.0);
  const PackingState sorted = bonded_packing(1, 1, 2e-9);
  std::cout << "re-sort: " << sorted.sorts << " sorts in " << sorted.rebuilds << " builds\n";
  REQUIRE(sorted.sorts > 5);
  REQUIRE(plain.sorts == 0);
  double fscale = 0, tscale = 0;
  for (const auto& [id, f] : plain.force) {
    fscale = std::max(fscale, f.norm());
    tscale = std::max(tscale, plain.torque.at(id).norm());
  }
  double worst_f = 0, worst_t = 0;
  for (const auto& [id, f] : plain.force) {
    worst_f = std::max(worst_f, (sorted.force.at(id) - f).norm() / fscale);
    worst_t = std::max(worst_t, (sorted.torque.at(id) - plain.torque.at(id)).norm() / tscale);
  }
  std::cout << "re-sort: worst force difference " << worst_f << ", torque " << worst_t << " (of the largest)\n";
  CHECK(worst_f < 1e-9);
  CHECK(worst_t < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// 8. Time step
// ---------------------------------------------------------------------------------------------

namespace {

/// The exact stability limit 2 / w_max of a free bonded pair of equal spheres (mass m,
/// moment of inertia j, contact point at a = L/2 from each centre): w_max^2 is the largest
/// eigenvalue of M^-1/2 K M^-1/2, K the 12 x 12 stiffness of the linearised parallel bond
/// (normal and shear springs at the contact point, bending and twisting springs) written
/// out here from the law's equations, independently of the solver's estimate.
double pair_critical_step(double kn, double ks, double rb, double a, double m, double j) {
  const double area = firn::pi * rb * rb, i_b = 0.25 * firn::pi * std::pow(rb, 4), j_b = 2 * i_b;
  const Vec3 n = Vec3::UnitX();
  using Vec12 = Eigen::Matrix<double, 12, 1>;
  auto forces = [&](const Vec12& q) {  // (u_i, theta_i, u_j, theta_j) -> (F_i, T_i, F_j, T_j)
    const Vec3 ui = q.segment<3>(0), ti = q.segment<3>(3), uj = q.segment<3>(6), tj = q.segment<3>(9);
    const Vec3 d = ui - uj - (a * ti + a * tj).cross(n);  // contact-point displacement
    const Vec3 f = -kn * area * d.dot(n) * n - ks * area * (d - d.dot(n) * n);
    const Vec3 th = ti - tj;
    const Vec3 mom = -ks * j_b * th.dot(n) * n - kn * i_b * (th - th.dot(n) * n);
    Vec12 out;
    out << f, -a * n.cross(f) + mom, -f, -a * n.cross(f) - mom;
    return out;
  };
  Eigen::Matrix<double, 12, 12> k;
  for (int c = 0; c < 12; ++c) k.col(c) = -forces(Vec12::Unit(c));
  Vec12 scale;
  for (int c = 0; c < 12; ++c) scale[c] = (c / 3) % 2 == 0 ? 1 / std::sqrt(m) : 1 / std::sqrt(j);
  const Eigen::Matrix<double, 12, 12> sym = scale.asDiagonal() * k * scale.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> eig(0.5 * (sym + sym.transpose()));
  return 2.0 / std::sqrt(eig.eigenvalues().maxCoeff());
}

/// A free bonded pair of 1 mm ice spheres (the usual gap), with the given bond.
std::unique_ptr<firn::Simulation> free_pair(const firn::BondParameters& bp, double dt, const firn::Material& m = ice(),
                                           bool unsafe = false) {
  auto cfg = config(dt);
  cfg.unsafe_timestep = unsafe;  // for runs that probe the stability limit itself
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(m);
  sim->particles().add(Vec3(0.5 * L, 0, 0), R, m.density, mat);
  sim->particles().add(Vec3(-0.5 * L, 0, 0), R, m.density, mat);
  sim->set_bond_law(make_bond_law());
  REQUIRE(sim->add_bonds({0, 1}, 1.01 * L, bp) == 1);
  return sim;
}

}  // namespace

TEST_CASE("the bond time-step limit: reported, the limit for the stiffest bonds, enforced by prepare()",
          "[bond][timestep]") {
  const double mass = sphere_mass(R, 917.0), inertia = 0.4 * mass * R * R;

  SECTION("kn = 9e10 N/m^3 (the paper's 90 GPa read as kn): finite, above the Rayleigh step") {
    firn::BondParameters bp;
    bp.radius_ratio = 0.5;
    bp.normal_stiffness = 9e10;
    auto sim = free_pair(bp, 1e-7);
    sim->prepare();
    const auto r = sim->time_step_report();
    std::cout << "time step, kn = 9e10: bond " << r.bond << " s, Rayleigh " << r.rayleigh << " s, contact " << r.contact
              << " s, limited by " << r.limited_by << "\n";
    REQUIRE(std::isfinite(r.bond));
    // Not above the pair's exact limit (eigenvalues of the linearised law, below), nor far below it.
    const double exact = pair_critical_step(9e10, 9e10 / 2.6, 0.5 * R, 0.5 * L, mass, inertia);
    std::cout << "  exact limit of the pair " << exact << " s: report / exact " << r.bond / exact << "\n";
    CHECK(r.bond <= exact);
    CHECK(r.bond > 0.5 * exact);
    CHECK(r.bond > r.rayleigh);
    CHECK(r.limited_by == "rayleigh");
  }

  SECTION("kn = 9e10 N/m^3 on soft ice (E = 10 MPa, Rayleigh step 5e-5 s): the bonds limit the step") {
    firn::BondParameters bp;
    bp.radius_ratio = 0.5;
    bp.normal_strength = bp.shear_strength = NEVER;
    bp.normal_stiffness = 9e10;
    auto probe = free_pair(bp, 1e-7, ice(0.2, 0.3, 0.0, 1e7));
    probe->prepare();
    const auto r = probe->time_step_report();
    std::cout << "time step, kn = 9e10 on soft ice: bond " << r.bond << " s, Rayleigh " << r.rayleigh << " s, contact "
              << r.contact << " s, limited by " << r.limited_by << "\n";
    CHECK(r.limited_by == "bond");
    CHECK(r.critical == r.bond);
    auto refused = free_pair(bp, 1.05 * r.bond, ice(0.2, 0.3, 0.0, 1e7));
    CHECK_THROWS_WITH(refused->prepare(), Catch::Contains("limited by the bond limit"));
    auto accepted = free_pair(bp, 0.95 * r.bond, ice(0.2, 0.3, 0.0, 1e7));
    CHECK_NOTHROW(accepted->prepare());
  }

  SECTION("Eb = 90 GPa (the literal reading, kn = Eb / L = 4.3e13 N/m^3): the bonds limit the step") {
    firn::BondParameters bp;
    bp.radius_ratio = 0.5;
    bp.young = 9e10;
    {
      auto sim = free_pair(bp, 1e-8);
      sim->prepare();
      const auto r = sim->time_step_report();
      std::cout << "time step, Eb = 90 GPa: bond " << r.bond << " s, Rayleigh " << r.rayleigh << " s, limited by "
                << r.limited_by << "\n";
      REQUIRE(std::isfinite(r.bond));
      CHECK(r.bond < r.rayleigh);
      CHECK(r.limited_by == "bond");
      CHECK(r.critical == r.bond);
      const double above = 1.05 * r.bond, below = 0.95 * r.bond;
      auto refused = free_pair(bp, above);
      CHECK_THROWS_WITH(refused->prepare(), Catch::Contains("limited by the bond limit"));
      auto accepted = free_pair(bp, below);
      CHECK_NOTHROW(accepted->prepare());
    }
  }
}

TEST_CASE("timestep_fraction fixes the step at that fraction of the critical one, bonds included", "[bond][timestep]") {
  firn::BondParameters bp;
  bp.radius_ratio = 0.5;
  bp.young = 9e10;  // the literal reading: the bond limits the step
  double critical = 0;
  {
    auto probe = free_pair(bp, 1e-9);
    probe->prepare();
    critical = probe->time_step_report().critical;
    REQUIRE(probe->time_step_report().limited_by == "bond");
  }
  auto cfg = config(1.0);  // ignored: the fraction sets the step
  cfg.timestep_fraction = 0.5;
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice());
  SECTION("before particles there is nothing to take it from") {
    CHECK_THROWS_WITH(sim->timestep(), Catch::Contains("the critical step is not known yet"));
  }
  SECTION("fixed by the first call, from what the simulation holds then") {
    sim->particles().add(Vec3(0.5 * L, 0, 0), R, 917.0, mat);
    sim->particles().add(Vec3(-0.5 * L, 0, 0), R, 917.0, mat);
    sim->set_bond_law(make_bond_law());
    REQUIRE(sim->add_bonds({0, 1}, 1.01 * L, bp) == 1);
    CHECK_FALSE(sim->timestep_fixed());
    CHECK(sim->timestep() == Approx(0.5 * critical).epsilon(1e-12));
    CHECK(sim->timestep_fixed());
    sim->run_steps(10);  // prepare() keeps it
    CHECK(sim->config().timestep == Approx(0.5 * critical).epsilon(1e-12));
    CHECK(sim->time_step_report().fraction() == Approx(0.5).epsilon(1e-12));
    CHECK(sim->time() == Approx(10 * 0.5 * critical).epsilon(1e-12));
  }
  SECTION("above 1 it is refused unless forced") {
    auto above = config(1.0);
    above.timestep_fraction = 1.2;
    CHECK_THROWS_WITH(make_simulation("hertz_mindlin", above), Catch::Contains("above the critical step"));
    above.unsafe_timestep = true;
    CHECK_NOTHROW(make_simulation("hertz_mindlin", above));
  }
}

namespace {

/// Largest kinetic energy over `steps` steps of a free pair vibrating in every mode, relative to the first.
double pair_energy_growth(const firn::BondParameters& bp, double dt, int steps) {
  auto sim = free_pair(bp, dt, ice(), true);
  auto& p = sim->particles();
  p.velocity[0] = Vec3(1e-3, 2e-3, -1e-3);
  p.velocity[1] = -p.velocity[0];
  p.angular_velocity[0] = Vec3(1.0, -2.0, 3.0);
  p.angular_velocity[1] = Vec3(-2.0, 1.0, 1.0);
  sim->prepare();
  const double e0 = sim->kinetic_energy();
  double emax = 0;
  try {
    for (int k = 0; k < steps; ++k) {
      sim->step();
      emax = std::max(emax, sim->kinetic_energy());
    }
  } catch (const firn::Error&) {
    return std::numeric_limits<double>::infinity();  // the watchdog stopped a run that blew up
  }
  return emax / e0;
}

}  // namespace

TEST_CASE("the reported bond time-step limit is a stability limit of a free bonded pair", "[bond][timestep]") {
  // A pair has modes the per-particle estimate sqrt(k / m) does not see: in the relative
  // motion both spheres move against each other (w^2 = 2 k / m), and the shear spring
  // couples translation and rotation. The exact limit of the pair (eigenvalues of the
  // linearised law, above) is checked first by running at 0.95 x and 1.05 x it; the
  // report must not be above it, and a run at 0.9 x the report must stay bounded.
  firn::BondParameters bp;
  bp.radius_ratio = 0.5;
  bp.young = 9e10;
  bp.normal_strength = bp.shear_strength = NEVER;
  double reported = 0;
  {
    auto probe = free_pair(bp, 1e-9);
    probe->prepare();
    reported = probe->time_step_report().bond;
  }
  const double kn = bp.young / L, mass = sphere_mass(R, 917.0);
  const double exact = pair_critical_step(kn, kn / 2.6, 0.5 * R, 0.5 * L, mass, 0.4 * mass * R * R);
  const double below = pair_energy_growth(bp, 0.95 * exact, 2000), above = pair_energy_growth(bp, 1.05 * exact, 2000);
  const double at_report = pair_energy_growth(bp, 0.9 * reported, 2000);
  std::cout << "bond step: reported " << reported << " s, exact for the pair " << exact << " s (report / exact "
            << reported / exact << "); KE growth at 0.95 x exact " << below << ", 1.05 x exact " << above
            << ", 0.9 x reported " << at_report << "\n";
  REQUIRE(below < 10);   // the analysis is right: stable just below,
  REQUIRE(above > 1e3);  // unstable just above
  CHECK(reported <= exact);
  CHECK(at_report < 10);
}

TEST_CASE("a bonded packing is stable at the reported bond time-step limit", "[bond][timestep]") {
  // The packing of the Newton's-third-law test with Eb = 90 GPa bonds (so that the bonds
  // set the step), run 3000 steps at 0.9 x the reported critical step: in a network each
  // sphere also moves against several neighbours, the kinetic energy must stay bounded.
  firn::BondParameters bp;
  bp.radius_ratio = 0.5;
  bp.young = 9e10;
  bp.normal_strength = bp.shear_strength = NEVER;
  double reported = 0;
  std::string limit;
  {
    auto probe = make_bonded_packing(config(1e-9), bp);
    probe->prepare();
    reported = probe->time_step_report().critical;
    limit = probe->time_step_report().limited_by;
  }
  REQUIRE(limit == "bond");
  auto sim = make_bonded_packing(config(0.9 * reported), bp);
  sim->prepare();
  const double e0 = sim->kinetic_energy();
  double emax = 0;
  for (int k = 0; k < 3000; ++k) {
    sim->step();
    emax = std::max(emax, sim->kinetic_energy());
  }
  std::cout << "packing at 0.9 x the reported bond step (" << 0.9 * reported << " s): max KE / initial KE = " << emax / e0
            << "\n";
  CHECK(emax < 10 * e0);
}

// ---------------------------------------------------------------------------------------------
// prepare() and the bond state
// ---------------------------------------------------------------------------------------------

TEST_CASE("prepare() does not advance the bonds: after k steps a pair pulled at v carries kn A v k dt", "[bond]") {
  // prepare() computes the forces once for the first half kick; the contact springs'
  // increments of that pass are discarded (simulation.cpp), the bond law's must be too,
  // or a pair that moves at the start carries one step's increment more than its
  // elongation.
  firn::SimulationConfig c = config(DT);
  c.sort_every = 0;
  auto sim = make_simulation("hertz_mindlin", c);
  const firn::Material m = ice();
  const Index mat = sim->materials().add(m);
  auto& p = sim->particles();
  const double v = 0.4;
  p.add(Vec3(0.5 * L, 0, 0), R, m.density, mat, Vec3(v, 0, 0));
  p.add(Vec3(-0.5 * L, 0, 0), R, m.density, mat);
  for (auto& f : p.flags) f |= firn::ParticleStore::fixed;
  sim->set_bond_law(make_bond_law());
  sim->add_bonds({0, 1}, 1.01 * L, pair_bond(NEVER, NEVER));
  const auto& s = sim->bonds();
  const double kn_a = s.kn[0] * bond_section(s, 0).area;
  for (int k = 1; k <= 10; ++k) {
    drive(p, 0, Vec3(v, 0, 0), Vec3::Zero(), DT);
    sim->step();  // the first step() calls prepare()
  }
  const double expected = kn_a * elongation(p);
  std::cout << "prepare: after 10 steps -Fn = " << -s.normal_force[0] << " N, kn A dL = " << expected << " N (ratio "
            << -s.normal_force[0] / expected << ")\n";
  CHECK(-s.normal_force[0] == Approx(expected).epsilon(1e-9));
}
