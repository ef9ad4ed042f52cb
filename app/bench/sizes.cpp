// firn-bench sizes: the paper's ice (E = 9 GPa, mu 0.3, e 0.2, rolling friction 0.2, hertz_mindlin
// with the epsd rolling spring) settled by sim:pack's settling to 500 kg/m^3 in an 8 x 8 x 6 mm
// box with a floor and four walls, under gravity: spheres of 1 and 0.25 mm, half the mass each
// (64 small ones to a large one), against 0.25 mm spheres alone. Each steps at half its critical
// step; particle-steps per second do not depend on the step, and a settled packing barely moves.
#include "bench/sizes.hpp"

#include <firn/packing.hpp>
#include <firn/simulation.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

namespace firn::bench {

namespace {

constexpr double small = 0.25e-3, large = 1e-3;

Wall plane(const Vec3& point, const Vec3& normal) {
  Wall w;
  w.kind = Wall::Kind::plane;
  w.plane.point = point;
  w.plane.normal = normal;
  return w;
}

std::unique_ptr<Simulation> packing(bool mixture, PluginRegistry& registry) {
  SimulationConfig config;
  config.timestep_fraction = 0.5;
  config.gravity = Vec3(0, 0, -9.81);
  config.threads = 1;
  auto sim = std::make_unique<Simulation>(config);
  Material ice;
  ice.name = "ice";
  ice.density = 917;
  ice.young = 9e9;
  ice.poisson = 0.3;
  ice.friction = 0.3;
  ice.restitution = 0.2;
  ice.rolling_friction = 0.2;
  const Index mat = sim->materials().add(ice);
  auto law = registry.create("hertz_mindlin");
  law->configure(Options{{"rolling", std::string("epsd")}});
  sim->set_contact_law(std::move(law));
  const Vec3 lo = Vec3::Zero(), hi(8e-3, 8e-3, 6e-3);
  PackingRequest request;
  request.region = PackingRegion::box(lo, hi);
  request.method = PackingMethod::settling;
  request.target_density = 500;
  request.particle_density = ice.density;
  if (mixture) {
    request.sizes.kind = SizeDistribution::Kind::fractions;
    request.sizes.fractions = {{large, 0.5}, {small, 0.5}};
  } else {
    request.diameter = small;
  }
  const PackingResult packed = generate_packing(request);
  for (std::size_t k = 0; k < packed.centres.size(); ++k) sim->particles().add(packed.centres[k], packed.radii[k], ice.density, mat);
  sim->add_wall(plane(lo, Vec3::UnitZ()));
  for (int a = 0; a < 2; ++a) {
    Vec3 normal = Vec3::Zero();
    normal[a] = 1.0;
    sim->add_wall(plane(lo, normal));
    sim->add_wall(plane(hi, -normal));
  }
  return sim;
}

struct SizesRun {
  double particle_steps_per_s = 0, seconds = 0, neighbor_seconds = 0, pairs_per_particle = 0;
  std::size_t particles = 0, rebuilds = 0;
};

SizesRun time_packing(Simulation& sim, std::int64_t steps) {
  const StepStats before = sim.stats();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run_steps(steps);
  SizesRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.particles = sim.particles().size();
  r.particle_steps_per_s = static_cast<double>(steps) * static_cast<double>(r.particles) / r.seconds;
  r.rebuilds = sim.stats().rebuilds - before.rebuilds;
  r.neighbor_seconds = sim.stats().neighbor - before.neighbor;
  r.pairs_per_particle = static_cast<double>(sim.stats().pairs_listed) / static_cast<double>(r.particles);
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int run_sizes(int repeat, std::int64_t steps, PluginRegistry& registry) {
  std::unique_ptr<Simulation> sims[2];
  for (int mixture = 0; mixture < 2; ++mixture) {
    const auto t0 = std::chrono::steady_clock::now();
    sims[mixture] = packing(mixture != 0, registry);
    sims[mixture]->run_steps(std::max<std::int64_t>(1, steps / 4));  // untimed: the first builds and contacts
    std::printf("sizes: %s packed and relaxed in %.3g s: %zu spheres, step %.3g s\n",
                mixture ? "1 and 0.25 mm" : "0.25 mm", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                sims[mixture]->particles().size(), sims[mixture]->timestep());
  }
  std::vector<double> rates[2];
  SizesRun last[2];
  for (int round = 1; round <= repeat; ++round)
    for (int mixture = 0; mixture < 2; ++mixture) {
      const SizesRun r = time_packing(*sims[mixture], steps);
      rates[mixture].push_back(r.particle_steps_per_s);
      last[mixture] = r;
      std::printf("sizes, %s: %zu spheres, %.4g particle-steps/s, %.3g s for %lld steps (neighbour %.3g s, %zu list "
                  "builds, %.2f listed pairs a sphere)\n",
                  mixture ? "two sizes 1:4" : "one size", r.particles, r.particle_steps_per_s, r.seconds,
                  static_cast<long long>(steps), r.neighbor_seconds, r.rebuilds, r.pairs_per_particle);
    }
  const double one_size = median(rates[0]);
  for (int mixture = 0; mixture < 2; ++mixture)
    std::printf("bench sizes packing=%s threads=1 particles=%zu steps=%lld particle_steps_per_s=%.4g ratio=%.3f\n",
                mixture ? "bimodal_1_4" : "one_size", last[mixture].particles, static_cast<long long>(steps),
                median(rates[mixture]), median(rates[mixture]) / one_size);
  return 0;
}

}  // namespace firn::bench
