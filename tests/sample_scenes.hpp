#pragma once
// Small scenes that several tests run the same way: the reference step against the production
// step (test_reference_step.cpp) and a distributed run at several rank counts (mpi/ranks_check.cpp).
// The caller's config gives the threads (and the ranks); the scene sets its own step.
#include "bond_helpers.hpp"
#include "physics_helpers.hpp"

#include <algorithm>
#include <memory>
#include <random>

namespace firn_test {

/// 600 ice spheres (soft: E = 1e7 Pa) dropped from a jittered lattice into a box, with the
/// automatic skin and re-sorts every 20 builds: they fall, hit the floor and pile up (step 1e-5 s).
inline std::unique_ptr<firn::Simulation> settling_box(firn::SimulationConfig cfg) {
  const firn::Material m = ice(0.2, 0.3, 0.0, 1e7);
  cfg.timestep = 1e-5;
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(m);
  const double spacing = 1.1e-3;
  add_box(*sim, Vec3::Zero(), spacing * Vec3(10, 6, 12), mat);
  for (const auto& [x, r] : jittered_lattice(10, 6, 10, Vec3::Zero(), spacing, 0.4e-3, 0.5e-3, 11))
    sim->particles().add(x, r, m.density, mat);
  return sim;
}

/// 6 x 6 x 6 bonded spheres between a floor and a lid that comes down at 5 m/s (step 2e-7 s,
/// re-sorts every 5 builds): the bonds near the lid break, and in 400 steps most of them.
inline std::unique_ptr<firn::Simulation> crushed_sample(firn::SimulationConfig cfg) {
  cfg.timestep = 2e-7;
  cfg.sort_every = 5;
  auto sim = make_simulation("hertz_mindlin", cfg);
  const firn::Material m = ice();
  const Index mat = sim->materials().add(m);
  auto& p = sim->particles();
  const double rmin = 0.46e-3, rmax = 0.49e-3;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (const auto& [x, r] : jittered_lattice(6, 6, 6, Vec3(-3e-3, -3e-3, -3e-3), 1e-3, rmin, rmax, 17))
    p.add(x, r, m.density, mat, 0.002 * Vec3(gauss(rng), gauss(rng), gauss(rng)));
  double low = 1.0, high = -1.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    low = std::min(low, p.position[i].z() - p.radius[i]);
    high = std::max(high, p.position[i].z() + p.radius[i]);
  }
  sim->add_wall(plane_wall("floor", Vec3(0, 0, low), Vec3(0, 0, 1), mat));
  firn::Wall lid = plane_wall("lid", Vec3(0, 0, high), Vec3(0, 0, -1), mat);
  lid.velocity = Vec3(0, 0, -5.0);
  sim->add_wall(std::move(lid));
  std::vector<Index> all(p.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Index>(i);
  firn::BondParameters bp;
  bp.radius_ratio = 0.3;
  bp.normal_strength = bp.shear_strength = 2e6;
  sim->set_bond_law(make_bond_law());
  sim->add_bonds(all, 1.1 * (rmin + rmax), bp);
  return sim;
}

}  // namespace firn_test
