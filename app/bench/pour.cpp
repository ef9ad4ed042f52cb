// firn-bench pour: 1 mm spheres (E = 9 MPa, dt 3e-6 s, LIGGGHTS's heap example's material) poured
// by built-in insertion onto a 50 mm square plate, in two set-ups: the plate in a walled box (a
// floor 30 mm below it and four walls 30 mm out), and the plate over an unbounded floor, on which
// what rolls off spreads as far as it goes. Issue 25 asks the second to cost no more per
// particle-step than the first: the neighbour search must not care how far the spheres spread.
#include "bench/pour.hpp"

#include <firn/simulation.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

namespace firn::bench {

namespace {

constexpr double radius = 0.5e-3, timestep = 3e-6, pour_time = 0.1, run_time = 0.3, rate = 20000.0;

Wall plane(const std::string& name, const Vec3& point, const Vec3& normal) {
  Wall w;
  w.name = name;
  w.kind = Wall::Kind::plane;
  w.plane.point = point;
  w.plane.normal = normal;
  return w;
}

std::unique_ptr<Simulation> pour(bool walled, PluginRegistry& registry) {
  SimulationConfig config;
  config.timestep = timestep;
  config.gravity = Vec3(0, 0, -9.81);
  config.threads = 1;
  auto sim = std::make_unique<Simulation>(config);
  Material ice;
  ice.name = "ice";
  ice.density = 917;
  ice.young = 9e6;
  ice.poisson = 0.3;
  ice.friction = 0.5;
  ice.restitution = 0.3;
  ice.rolling_friction = 0.2;
  const Index mat = sim->materials().add(ice);
  auto law = registry.create("hertz_mindlin");
  law->configure(Options{{"rolling", std::string("epsd")}});
  sim->set_contact_law(std::move(law));
  Wall plate = plane("plate", Vec3::Zero(), Vec3::UnitZ());
  plate.plane.axis_u = Vec3::UnitX();
  plate.plane.half_u = plate.plane.half_v = 25e-3;
  sim->add_wall(plate);
  sim->add_wall(plane("floor", Vec3(0, 0, -30e-3), Vec3::UnitZ()));
  if (walled)
    for (int a = 0; a < 2; ++a)
      for (double side : {-1.0, 1.0}) {
        Vec3 point = Vec3::Zero(), normal = Vec3::Zero();
        point[a] = 30e-3 * side;
        normal[a] = -side;
        sim->add_wall(plane("side", point, normal));
      }
  Insertion insertion;
  insertion.name = "pour";
  insertion.region = PackingRegion::box(Vec3(-10e-3, -10e-3, 40e-3), Vec3(10e-3, 10e-3, 46e-3));
  insertion.rate = rate;
  insertion.diameter = 2 * radius;
  insertion.density = ice.density;
  insertion.material = mat;
  insertion.velocity = Vec3(0, 0, -1.0);
  insertion.until_time = pour_time;
  sim->add_insertion(insertion);
  return sim;
}

struct PourRun {
  double particle_steps_per_s = 0, seconds = 0, neighbor_seconds = 0;
  std::size_t particles = 0, rebuilds = 0;
  double spread = 0;  ///< the farthest sphere from the axis at the end, m
};

PourRun time_pour(bool walled, PluginRegistry& registry) {
  auto sim = pour(walled, registry);
  const auto steps = static_cast<std::int64_t>(run_time / timestep);
  double particle_steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t done = 0; done < steps; done += 100) {
    sim->run_steps(100);
    particle_steps += 100.0 * static_cast<double>(sim->particles().size());
  }
  PourRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.particle_steps_per_s = particle_steps / r.seconds;
  r.particles = sim->particles().size();
  r.rebuilds = sim->stats().rebuilds;
  r.neighbor_seconds = sim->stats().neighbor;
  for (const Vec3& x : sim->particles().position) r.spread = std::max(r.spread, std::hypot(x.x(), x.y()));
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int run_pour(int repeat, PluginRegistry& registry) {
  std::vector<double> rates[2];
  PourRun last[2];
  for (int round = 1; round <= repeat; ++round) {
    for (int walled = 1; walled >= 0; --walled) {
      const PourRun r = time_pour(walled != 0, registry);
      rates[walled].push_back(r.particle_steps_per_s);
      last[walled] = r;
      std::printf("pour onto a plate, %s: %zu spheres, %.4g particle-steps/s, %.3g s (neighbour %.2f s, %zu list "
                  "builds), farthest %.3g m from the axis\n",
                  walled ? "walled box" : "unbounded floor", r.particles, r.particle_steps_per_s, r.seconds,
                  r.neighbor_seconds, r.rebuilds, r.spread);
    }
  }
  const double walled_rate = median(rates[1]);
  for (int walled = 1; walled >= 0; --walled)
    std::printf("bench pour floor=%s threads=1 particles=%zu steps=%lld particle_steps_per_s=%.4g ratio=%.3f "
                "spread_m=%.3g\n",
                walled ? "walled" : "unbounded", last[walled].particles,
                static_cast<long long>(run_time / timestep), median(rates[walled]), median(rates[walled]) / walled_rate,
                last[walled].spread);
  return 0;
}

}  // namespace firn::bench
