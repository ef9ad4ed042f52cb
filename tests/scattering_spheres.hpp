#pragma once
// A small, lively test scene shared by the skin and reference-step tests, and a particle-by-
// particle comparison of two runs.
#include "physics_helpers.hpp"
#include "tool_helpers.hpp"

#include <memory>
#include <random>

namespace firn_test {

using firn::Index;
using firn::Vec3;

/// 512 ice spheres (8 x 8 x 8, 0.45-0.5 mm) with random velocities up to 0.1 m/s, 0.02-0.12 mm apart
/// at most, over a floor under gravity, in a box: they collide with each other and the walls
/// while most listed pairs stay apart. No re-sorts, so list builds do not renumber them. With
/// `plate`, a meshed plate comes down on them at 0.3 m/s, turning slowly.
/// `ranks`: over MPI ranks (tests/mpi/ranks_check.cpp).
inline std::unique_ptr<firn::Simulation> scattering_spheres(double skin, int threads, bool plate = false,
                                                            std::shared_ptr<firn::Communicator> ranks = nullptr) {
  auto cfg = config(1e-6, Vec3(0, 0, -9.81), threads);
  cfg.skin = skin;
  cfg.communicator = std::move(ranks);
  cfg.sort_every = 0;
  auto sim = make_simulation("hertz_mindlin", cfg, {{"rolling", std::string("epsd2")}});
  const Index mat = sim->materials().add(ice(0.5, 0.3, 0.1, 1e7));
  const double spacing = 1.02e-3;
  add_box(*sim, Vec3::Zero(), spacing * Vec3(8, 8, 9), mat);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (const auto& [x, r] : jittered_lattice(8, 8, 8, Vec3::Zero(), spacing, 0.45e-3, 0.5e-3, 3))
    sim->particles().add(x, r, 917.0, mat, Vec3(u(rng), u(rng), u(rng)));
  if (plate) {
    firn::Tool tool = make_tool("plate", plate_mesh(3.5e-3, 4), mat, Vec3(4e-3, 4e-3, 8.3e-3));
    tool.set_motion(constant_motion(Vec3(0, 0, -0.3), Vec3(0, 0, 20.0)), 0.0);
    sim->add_tool(std::move(tool));
  }
  return sim;
}

inline std::size_t differing_particles(const firn::Simulation& a, const firn::Simulation& b) {
  const firn::ParticleStore &p = a.particles(), &q = b.particles();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    differ += p.position[i] != q.position[i] || p.velocity[i] != q.velocity[i] ||
              p.angular_velocity[i] != q.angular_velocity[i];
  return differ;
}


}  // namespace firn_test
