#pragma once
// Shared set-up for the bond tests (test_bonds.cpp): the parallel bond law, the
// bond's section properties, a bonded pair whose motion the test imposes, and
// the resultant force and torque of a set of particles.
#include "physics_helpers.hpp"

#include <firn/bond.hpp>

#include <cmath>
#include <memory>

namespace firn_test {

/// The in-tree parallel bond law, configured.
inline std::unique_ptr<firn::BondLaw> make_bond_law(const firn::Options& options = {}) {
  auto law = registry().create_bond("parallel_bond");
  law->configure(options);
  return law;
}

/// Section of bond b: Rb, A = pi Rb^2, I = pi Rb^4 / 4, J = 2 I.
struct BondSection {
  double radius, area, inertia, polar;
};
inline BondSection bond_section(const firn::BondStore& s, std::size_t b) {
  const double rb = s.radius[b];
  const double inertia = 0.25 * firn::pi * std::pow(rb, 4);
  return {rb, firn::pi * rb * rb, inertia, 2.0 * inertia};
}

/// Imposes a motion on a fixed particle for the coming step: the solver does not
/// integrate fixed particles, so the test moves it (position += v dt) and sets the
/// velocities the bond law reads. Call it before Simulation::step().
inline void drive(firn::ParticleStore& p, std::size_t i, const Vec3& v, const Vec3& w, double dt) {
  p.position[i] += dt * v;
  p.velocity[i] = v;
  p.angular_velocity[i] = w;
}

/// Two fixed ice spheres of radius r, centres on the x axis at distance 2 r + gap:
/// particle 0 at +x (the bond's first particle i, so the bond normal n = (x0 - x1)/|.|
/// is +x), particle 1 at -x; bonded with `bond`, hertz_mindlin for contacts, no
/// re-sorting (so indices stay ids), prepared while at rest (so that prepare()'s force
/// pass adds nothing to the bond). The test imposes the motion with drive().
struct BondedPair {
  std::unique_ptr<firn::Simulation> sim;
  double radius = 0, gap = 0, rest = 0;
};
inline BondedPair bonded_pair(double r, double gap, const firn::BondParameters& bond, double dt,
                              const firn::Options& law_options = {}, const firn::Material& m = ice()) {
  firn::SimulationConfig c = config(dt);
  c.sort_every = 0;
  BondedPair out;
  out.sim = make_simulation("hertz_mindlin", c);
  out.radius = r;
  out.gap = gap;
  out.rest = 2 * r + gap;
  const Index mat = out.sim->materials().add(m);
  auto& p = out.sim->particles();
  p.add(Vec3(0.5 * out.rest, 0, 0), r, m.density, mat);
  p.add(Vec3(-0.5 * out.rest, 0, 0), r, m.density, mat);
  for (auto& f : p.flags) f |= firn::ParticleStore::fixed;
  out.sim->set_bond_law(make_bond_law(law_options));
  out.sim->add_bonds({0, 1}, out.rest * 1.01, bond);
  out.sim->prepare();
  return out;
}

/// Sum of the forces, and of the torques about `origin`, that act on all particles.
struct Resultant {
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  double force_scale = 0, torque_scale = 0;  ///< sums of the magnitudes, for relative checks
};
inline Resultant resultant(const firn::ParticleStore& p, const Vec3& origin = Vec3::Zero()) {
  Resultant r;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.position[i] - origin;
    r.force += p.force[i];
    r.torque += x.cross(p.force[i]) + p.torque[i];
    r.force_scale += p.force[i].norm();
    r.torque_scale += x.norm() * p.force[i].norm() + p.torque[i].norm();
  }
  return r;
}

}  // namespace firn_test
