#pragma once
// Shared set-up for the physics tests (test_contact_laws.cpp, test_parallel.cpp,
// test_neighbor.cpp): plugin loading, the ice material, walls, a box, random
// packings and the analytic Hertz formulas the tests compare against.
#include <firn/plugin.hpp>
#include <firn/simulation.hpp>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#ifndef FIRN_TEST_PLUGIN_DIR
#error "FIRN_TEST_PLUGIN_DIR must name the directory holding the built firn_*.so plugins"
#endif

namespace firn_test {

using firn::Index;
using firn::Vec3;

/// One registry for the whole test process (plugins stay loaded anyway).
inline firn::PluginRegistry& registry() {
  static firn::PluginRegistry r({std::filesystem::path(FIRN_TEST_PLUGIN_DIR)});
  return r;
}

/// A configured contact law from the in-tree plugins.
inline std::unique_ptr<firn::ContactLaw> make_law(const std::string& name, const firn::Options& options = {}) {
  auto law = registry().create(name);
  law->configure(options);
  return law;
}

/// Ice as in the paper (Table 1): 917 kg/m^3, E = 9 GPa, nu = 0.3; the rest chosen per test.
inline firn::Material ice(double restitution = 0.2, double friction = 0.3, double rolling_friction = 0.0,
                          double young = 9e9) {
  firn::Material m;
  m.name = "ice";
  m.density = 917.0;
  m.young = young;
  m.poisson = 0.3;
  m.friction = friction;
  m.restitution = restitution;
  m.rolling_friction = rolling_friction;
  return m;
}

/// A simulation with the named law. The caller adds materials, particles and walls.
inline std::unique_ptr<firn::Simulation> make_simulation(const std::string& law, firn::SimulationConfig config,
                                                         const firn::Options& options = {}) {
  auto sim = std::make_unique<firn::Simulation>(config);
  sim->set_contact_law(make_law(law, options));
  return sim;
}

inline firn::SimulationConfig config(double dt, const Vec3& gravity = Vec3::Zero(), int threads = 1) {
  firn::SimulationConfig c;
  c.timestep = dt;
  c.gravity = gravity;
  c.threads = threads;
  return c;
}

/// An infinite plane wall through `point`; particles live on the side `normal` points to.
inline firn::Wall plane_wall(const std::string& name, const Vec3& point, const Vec3& normal, Index material) {
  firn::Wall w;
  w.name = name;
  w.kind = firn::Wall::Kind::plane;
  w.plane.point = point;
  w.plane.normal = normal;
  w.material = material;
  return w;
}

/// Six (or five, without a lid) inward-facing plane walls of the box [lo, hi].
inline void add_box(firn::Simulation& sim, const Vec3& lo, const Vec3& hi, Index material, bool lid = true) {
  sim.add_wall(plane_wall("x-", lo, Vec3::UnitX(), material));
  sim.add_wall(plane_wall("x+", hi, -Vec3::UnitX(), material));
  sim.add_wall(plane_wall("y-", lo, Vec3::UnitY(), material));
  sim.add_wall(plane_wall("y+", hi, -Vec3::UnitY(), material));
  sim.add_wall(plane_wall("z-", lo, Vec3::UnitZ(), material));
  if (lid) sim.add_wall(plane_wall("z+", hi, -Vec3::UnitZ(), material));
}

/// Mass of a solid sphere.
inline double sphere_mass(double radius, double density) { return density * 4.0 / 3.0 * firn::pi * std::pow(radius, 3); }

/// E* of a material pair (the solver's mixing rule, written out again).
inline double young_eff(const firn::Material& a, const firn::Material& b) {
  return 1.0 / ((1 - a.poisson * a.poisson) / a.young + (1 - b.poisson * b.poisson) / b.young);
}

/// G* of a material pair (Mindlin): 1 / (2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2).
inline double shear_eff(const firn::Material& a, const firn::Material& b) {
  return 1.0 / (2 * (2 - a.poisson) * (1 + a.poisson) / a.young + 2 * (2 - b.poisson) * (1 + b.poisson) / b.young);
}

/// Elastic Hertz force 4/3 E* sqrt(R*) d^1.5.
inline double hertz_force(double e_eff, double r_eff, double overlap) {
  return 4.0 / 3.0 * e_eff * std::sqrt(r_eff) * std::pow(overlap, 1.5);
}

/// Elastic energy of a Hertz contact, the integral of hertz_force: 8/15 E* sqrt(R*) d^2.5.
inline double hertz_energy(double e_eff, double r_eff, double overlap) {
  return 8.0 / 15.0 * e_eff * std::sqrt(r_eff) * std::pow(overlap, 2.5);
}

/// Elastic energy of every particle-particle and particle-wall contact, from the geometry
/// alone. Pairs come from sim.neighbors(), which lists every touching pair (the half-skin
/// rule); `brute_force` checks all pairs instead. Plane walls only.
inline double hertz_elastic_energy(const firn::Simulation& sim, bool brute_force = false) {
  const auto& p = sim.particles();
  const auto& mats = sim.materials();
  double e = 0.0;
  auto pair = [&](std::size_t i, std::size_t j) {
    const double d = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).norm();
    if (d > 0)
      e += hertz_energy(young_eff(mats[p.material[i]], mats[p.material[j]]),
                        p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]), d);
  };
  if (brute_force) {
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) pair(i, j);
  } else {
    const auto& nl = sim.neighbors();
    for (std::size_t k = 0; k < nl.first.size(); ++k)
      pair(static_cast<std::size_t>(nl.first[k]), static_cast<std::size_t>(nl.second[k]));
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    for (const auto& w : sim.walls()) {
      const auto hit = w.hit(p.position[i], p.radius[i]);
      if (hit) e += hertz_energy(young_eff(mats[p.material[i]], mats[w.material]), p.radius[i], hit->overlap);
    }
  return e;
}

/// Index of the particle with the given stable id (particles move in memory when re-sorted).
inline std::size_t index_of(const firn::ParticleStore& p, std::int64_t id) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  throw std::runtime_error("no particle with id " + std::to_string(id));
}

/// Index k in sim.neighbors() of the pair of particles with ids a and b, or -1.
inline long pair_slot(const firn::Simulation& sim, std::int64_t a, std::int64_t b) {
  const auto& p = sim.particles();
  const auto& nl = sim.neighbors();
  for (std::size_t k = 0; k < nl.first.size(); ++k) {
    const auto ia = p.id[static_cast<std::size_t>(nl.first[k])], ib = p.id[static_cast<std::size_t>(nl.second[k])];
    if ((ia == a && ib == b) || (ia == b && ib == a)) return static_cast<long>(k);
  }
  return -1;
}

/// Random non-overlapping spheres: one per cell of a lattice with spacing `spacing`
/// starting at `lo` (nx x ny x nz cells), radius uniform in [rmin, rmax] (rmax <= spacing/2),
/// centre uniform in the part of the cell where the sphere stays inside it.
inline std::vector<std::pair<Vec3, double>> jittered_lattice(int nx, int ny, int nz, const Vec3& lo, double spacing,
                                                             double rmin, double rmax, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::pair<Vec3, double>> out;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double r = rmin + (rmax - rmin) * u(rng);
        const Vec3 corner = lo + spacing * Vec3(i, j, k);
        Vec3 x;
        for (int a = 0; a < 3; ++a) x[a] = corner[a] + r + (spacing - 2 * r) * u(rng);
        out.emplace_back(x, r);
      }
  return out;
}

}  // namespace firn_test
