// firn-bench: kernel benchmarks on the paper's ice parameters. Not a unit test:
// it measures, it does not assert. Each benchmark ends with one machine-readable
// line per thread count (`tools`, `features`: per variant), e.g.
//   bench granular threads=1 particles=10000 steps=20000 particle_steps_per_s=2.1e+07
// and, for granular with more than one thread, what as many one-thread runs side by side reach:
//   bench granular side_by_side=2 particles=10000 steps=20000 particle_steps_per_s=4.0e+07
// With --repeat N (granular) the thread counts run in N rounds and these lines give medians (runs=N).
// Usage: firn-bench [granular|bonded|tools|all|features] [--steps N] [--particles N] [--threads 1,2] [--no-side-by-side] [--repeat N] [--relax N] [--plugins DIR] [--cache DIR]
#include <CLI/CLI.hpp>

#include <firn/communicator.hpp>
#include <firn/build_info.hpp>
#include <firn/io.hpp>
#include <firn/packing.hpp>
#include <firn/plugin.hpp>
#include <firn/simulation.hpp>

#include "bench/pour.hpp"
#include "bench/sizes.hpp"
#include "passive_wait.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace firn;

struct Args {
  std::string which = "granular";
  std::int64_t steps = 20000;
  std::int64_t relax = 2000;  ///< untimed steps at the paper's step before timing
  int particles = 10000;
  std::vector<int> threads{1, 2};
  bool side_by_side = true;  ///< granular: time one-thread runs side by side too (when threads go above 1)
  int repeat = 1;            ///< granular: rounds of every thread count in turn; the summary gives medians
  std::filesystem::path plugins;
  std::filesystem::path cache;  ///< settled packings are kept here between runs
  double bonded_scale = 1.0;    ///< bonded: the sample's size, x (about 10,500 spheres x scale^3)
  std::shared_ptr<Communicator> ranks;  ///< under mpirun (an MPI build): bonded runs over the ranks
};

Material ice() {
  Material m;  // the paper's Table 1
  m.name = "ice";
  m.density = 917;
  m.young = 9e9;
  m.poisson = 0.3;
  m.friction = 0.3;
  m.restitution = 0.2;
  m.rolling_friction = 0.2;
  return m;
}

/// The timed runs' set-up: the paper's step (unless told otherwise) and 1 g.
SimulationConfig bench_config(int threads, double dt = 1e-7) {
  SimulationConfig cfg;
  cfg.timestep = dt;
  cfg.gravity = Vec3(0, 0, -9.81);
  cfg.threads = threads;
  return cfg;
}

Wall plane(const std::string& name, Vec3 point, Vec3 normal) {
  Wall w;
  w.name = name;
  w.kind = Wall::Kind::plane;
  w.plane.point = point;
  w.plane.normal = normal;
  return w;
}

/// A box of plane walls with `n` spheres of 1 mm on a jittered lattice above its floor.
void fill_box(Simulation& sim, int n, double side, const Material& material) {
  const Index mat = sim.materials().add(material);
  const double d = 1e-3, spacing = 1.05 * d;
  const int per_row = static_cast<int>(side / spacing);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-0.02 * d, 0.02 * d);
  for (int k = 0; k < n; ++k) {
    const int ix = k % per_row, iy = (k / per_row) % per_row, iz = k / (per_row * per_row);
    const Vec3 x(-0.5 * side + (ix + 0.5) * spacing + jitter(rng), -0.5 * side + (iy + 0.5) * spacing + jitter(rng),
                 (iz + 0.5) * spacing);
    sim.particles().add(x, 0.5 * d, 917, mat);
  }
  sim.add_wall(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  sim.add_wall(plane("x-", Vec3(-0.5 * side, 0, 0), Vec3::UnitX()));
  sim.add_wall(plane("x+", Vec3(0.5 * side, 0, 0), -Vec3::UnitX()));
  sim.add_wall(plane("y-", Vec3(0, -0.5 * side, 0), Vec3::UnitY()));
  sim.add_wall(plane("y+", Vec3(0, 0.5 * side, 0), -Vec3::UnitY()));
}

std::unique_ptr<ContactLaw> hertz(PluginRegistry& registry) {
  auto law = registry.create("hertz_mindlin");
  law->configure(Options{{"rolling", std::string("epsd")}});
  return law;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The settled packing is cached (hex floats, exact) so reruns skip the settling.
void save_packing(const std::filesystem::path& file, const ParticleStore& p) {
  std::filesystem::create_directories(file.parent_path());
  const std::filesystem::path tmp = file.string() + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) return;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 &x = p.position[i], &v = p.velocity[i], &w = p.angular_velocity[i];
    std::fprintf(f, "%a %a %a %a %a %a %a %a %a %a\n", x.x(), x.y(), x.z(), v.x(), v.y(), v.z(), w.x(), w.y(), w.z(),
                 p.radius[i]);
  }
  if (std::fclose(f) == 0) std::filesystem::rename(tmp, file);
}

bool load_packing(const std::filesystem::path& file, ParticleStore& p, int expected) {
  FILE* f = std::fopen(file.c_str(), "r");
  if (!f) return false;
  double q[10];
  while (std::fscanf(f, "%la %la %la %la %la %la %la %la %la %la", &q[0], &q[1], &q[2], &q[3], &q[4], &q[5], &q[6],
                     &q[7], &q[8], &q[9]) == 10)
    p.add(Vec3(q[0], q[1], q[2]), q[9], ice().density, 0, Vec3(q[3], q[4], q[5]), Vec3(q[6], q[7], q[8]));
  std::fclose(f);
  return static_cast<int>(p.size()) == expected;
}

/// A closed box [-half, half]^2 x [0, thickness] (body frame, lower face at z = 0,
/// outward normals) whose lower face is an n x n grid of squares split in two
/// (2 n^2 triangles). Each side is a fan from one upper corner to the lower face's
/// edge vertices (n + 1 triangles), so the mesh stays closed without T-junctions;
/// the upper face is 2 triangles. n = 1 is the 12-triangle box.
TriangleMesh plate_box(double half, double thickness, int n, const std::string& name) {
  std::vector<Vec3> v;
  std::vector<TriangleMesh::Triangle> t;
  // One formula for every coordinate, so the constructor joins shared vertices exactly.
  auto coord = [&](int i) { return -half + 2.0 * half * i / n; };
  auto add = [&](double x, double y, double z) {
    v.emplace_back(x, y, z);
    return static_cast<Index>(v.size() - 1);
  };
  const Index base = static_cast<Index>(v.size());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) add(coord(i), coord(j), 0.0);
  auto at = [&](int i, int j) { return static_cast<Index>(base + j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {  // normal -z
      t.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
      t.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
    }
  // The lower face's boundary, counter-clockwise seen from above, one side at a time.
  const std::vector<std::pair<int, int>> side_start{{0, 0}, {n, 0}, {n, n}, {0, n}};
  const std::vector<std::pair<int, int>> side_step{{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  for (int s = 0; s < 4; ++s) {
    const auto [i0, j0] = side_start[s];
    const auto [di, dj] = side_step[s];
    const Index first_up = add(coord(i0), coord(j0), thickness);
    const Index last_up = add(coord(i0 + n * di), coord(j0 + n * dj), thickness);
    for (int k = 0; k < n; ++k)
      t.push_back({at(i0 + k * di, j0 + k * dj), at(i0 + (k + 1) * di, j0 + (k + 1) * dj), first_up});
    t.push_back({at(i0 + n * di, j0 + n * dj), last_up, first_up});
  }
  const Index a = add(coord(0), coord(0), thickness), b = add(coord(n), coord(0), thickness),
              c = add(coord(n), coord(n), thickness), d = add(coord(0), coord(n), thickness);
  t.push_back({a, b, c});  // normal +z
  t.push_back({a, c, d});
  return TriangleMesh(std::move(v), t, name);
}

/// The tools benchmarks' plate: 24 x 24 x 2 mm.
constexpr double plate_half = 0.012, plate_thickness = 0.002;

/// Where the plate rests on the settled packing. Its top is rough (the 10,000-sphere
/// packing's 1 mm columns end anywhere from 10 to 19 mm up, and its highest sphere
/// stands 0.8 mm above the next), so a plate on the highest sphere would touch one
/// particle. Instead the plate's lower face goes at the surface's median height (the
/// highest z + r in each 1 mm column under the plate), and the spheres reaching more
/// than 0.1 r above it are removed: those within 0.1 r touch it, as the top layer
/// under a plate would.
struct PlateSite {
  double lower_face = 0.0;  ///< z of the plate's lower face, m
  std::size_t columns = 0;  ///< 1 mm columns under the plate holding a sphere
  ParticleStore kept;       ///< the packing less the spheres above the lower face
};

PlateSite plate_site(const ParticleStore& packing) {
  const double half = plate_half;
  const int columns = static_cast<int>(std::lround(2 * half / 1e-3));
  auto cell = [&](double x) { return std::clamp(static_cast<int>(std::floor((x + half) / 1e-3)), 0, columns - 1); };
  std::vector<double> column_top(static_cast<std::size_t>(columns * columns), -1.0);
  for (std::size_t i = 0; i < packing.size(); ++i) {
    double& top = column_top[static_cast<std::size_t>(cell(packing.position[i].y()) * columns +
                                                      cell(packing.position[i].x()))];
    top = std::max(top, packing.position[i].z() + packing.radius[i]);
  }
  std::erase(column_top, -1.0);
  std::nth_element(column_top.begin(), column_top.begin() + column_top.size() / 2, column_top.end());
  PlateSite site;
  site.lower_face = column_top[column_top.size() / 2];
  site.columns = column_top.size();
  for (std::size_t i = 0; i < packing.size(); ++i)
    if (packing.position[i].z() + packing.radius[i] <= site.lower_face + 0.1 * packing.radius[i])
      site.kept.add(packing.position[i], packing.radius[i], ice().density, packing.material[i], packing.velocity[i],
                    packing.angular_velocity[i]);
  return site;
}

/// The plate as a tool of material 0, its lower face (cut n x n) at `lower_face_at`.
Tool plate_tool(const std::string& name, int n, const Vec3& lower_face_at) {
  Tool tool;
  tool.name = name;
  tool.mesh = plate_box(plate_half, plate_thickness, n, name);
  tool.material = 0;
  tool.position = lower_face_at;
  return tool;
}

/// The firn_*.so files mapped into this process (what dlopen really loaded).
std::vector<std::string> mapped_plugins() {
  std::vector<std::string> names;
  FILE* f = std::fopen("/proc/self/maps", "r");
  if (!f) return names;
  char line[4096];
  while (std::fgets(line, sizeof line, f)) {
    std::string s(line);
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    const std::size_t slash = s.rfind('/');
    if (slash == std::string::npos) continue;
    const std::string file = s.substr(slash + 1);
    if (file.rfind("firn_", 0) == 0 && file.size() > 3 && file.compare(file.size() - 3, 3, ".so") == 0 &&
        std::find(names.begin(), names.end(), file) == names.end())
      names.push_back(file);
  }
  std::fclose(f);
  std::sort(names.begin(), names.end());
  return names;
}

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& item : items) s += (s.empty() ? "" : ",") + item;
  return s.empty() ? "(none)" : s;
}

// The cost of each feature a scene can switch on: the same settled packing on one
// thread with one thing changed, as a ratio to the baseline (hertz_mindlin + epsd,
// mu_r = 0.2, 5 walls, no bonds, no tool, no output). A 1e-12 s step freezes the
// packing, so every variant computes the same contacts (with the real step, no walls
// or another law's stiffness would change the packing), bonds stay at their rest
// length and none breaks. Every "off" state has its row too (a bond law without
// bonds, a tool out of reach, mu_r = 0), and `baseline_again` (last) repeats the
// baseline: the spread between the two is the noise floor of the run. All variants
// are set up first, then timed in interleaved turns (every other round in reverse),
// so that load from other jobs on a shared machine falls on every variant alike. The variants get a registry of their own,
// which loads a law's plugin when a variant names it: the lines printed say which.
void run_features(const Args& args, PluginRegistry& main_registry, const ParticleStore& settled,
                  const std::vector<Wall>& walls) {
  enum class ToolCase { none, far, on_top };
  struct Variant {
    std::string name;
    std::string law = "hertz_mindlin", rolling = "epsd";
    double rolling_friction = 0.2;
    bool walls = true;
    std::string bond_law{};  ///< empty: none set
    bool bonds = false;    ///< bonds between every two spheres closer than 1.1 d
    ToolCase tool = ToolCase::none;
    bool trimmed = false;  ///< the packing less the spheres above the plate (the plate's site)
    std::int64_t output_every = 0;  ///< steps between particle frames (ParticleSeriesWriter); 0: none
    std::string reference{};  ///< a variant the line adds a second ratio against
  };
  const std::int64_t every = std::max<std::int64_t>(1, args.steps / 20);  // 20 frames in the timed run
  const std::vector<Variant> variants{
      {.name = "baseline_hertz_epsd"},
      {.name = "rolling_model_none", .rolling = "none"},
      {.name = "rolling_friction_zero", .rolling_friction = 0.0},
      {.name = "rolling_cdt", .rolling = "cdt"},
      {.name = "linear_spring_dashpot_epsd", .law = "linear_spring_dashpot"},
      {.name = "no_walls", .walls = false},
      {.name = "bond_law_no_bonds", .bond_law = "parallel_bond"},
      {.name = "bonds_within_1.1d", .bond_law = "parallel_bond", .bonds = true},
      {.name = "tool_plate12_out_of_reach", .tool = ToolCase::far},
      {.name = "top_trimmed_no_tool", .trimmed = true},
      {.name = "tool_plate12_on_top", .tool = ToolCase::on_top, .trimmed = true, .reference = "top_trimmed_no_tool"},
      {.name = "particle_output_every_" + std::to_string(every), .output_every = every},
      {.name = "baseline_again"},
  };
  PluginRegistry registry(main_registry.search_dirs());
  std::printf("features: plugin files found: %s; loaded by the features' registry before any variant: %s\n",
              [&] {
                std::vector<std::string> names;
                for (const auto& f : registry.discover()) names.push_back(f.name);
                return join(names);
              }().c_str(),
              join(registry.loaded()).c_str());
  const PlateSite site = plate_site(settled);
  const std::filesystem::path out_dir =
      std::filesystem::temp_directory_path() / ("firn-bench-output-" + std::to_string(getpid()));
  std::vector<std::unique_ptr<Simulation>> sims;
  std::vector<std::unique_ptr<io::ParticleSeriesWriter>> writers;
  std::vector<StepStats> before(variants.size());
  std::size_t loaded_for_baseline = 0;
  std::vector<std::string> mapped_for_baseline;
  for (std::size_t k = 0; k < variants.size(); ++k) {
    const Variant& v = variants[k];
    auto& sim = *sims.emplace_back(std::make_unique<Simulation>(bench_config(1, 1e-12)));
    Material m = ice();
    m.rolling_friction = v.rolling_friction;
    sim.materials().add(m);
    sim.particles() = v.trimmed ? site.kept : settled;
    if (v.walls)
      for (const auto& w : walls) sim.add_wall(w);
    const std::vector<std::string> loaded_before = registry.loaded();
    auto law = registry.create(v.law);
    law->configure(Options{{"rolling", v.rolling}});
    sim.set_contact_law(std::move(law));
    if (!v.bond_law.empty()) sim.set_bond_law(registry.create_bond(v.bond_law));
    if (v.bonds) {
      std::vector<Index> all(sim.particles().size());
      for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Index>(i);
      BondParameters bond;  // the bonded benchmark's bonds, too strong to break
      bond.radius_ratio = 0.2;
      bond.young = 9e10;
      bond.normal_strength = bond.shear_strength = 1e12;
      sim.add_bonds(all, 1.1e-3, bond);
    }
    if (v.tool == ToolCase::far) sim.add_tool(plate_tool(v.name, 1, Vec3(0, 0, 1.0)));  // 1 m above the box
    if (v.tool == ToolCase::on_top) sim.add_tool(plate_tool(v.name, 1, Vec3(0, 0, site.lower_face)));
    writers.emplace_back(v.output_every > 0 ? std::make_unique<io::ParticleSeriesWriter>(out_dir / v.name) : nullptr);
    if (registry.loaded() != loaded_before)
      std::printf("features: setting up %s loaded a plugin: the registry now holds %s\n", v.name.c_str(),
                  join(registry.loaded()).c_str());
    if (k == 0) {
      loaded_for_baseline = registry.loaded().size();
      mapped_for_baseline = mapped_plugins();
      std::printf("features: after the baseline's set-up the features' registry holds %s; mapped into the process "
                  "(/proc/self/maps): %s\n",
                  join(registry.loaded()).c_str(), join(mapped_for_baseline).c_str());
    }
    sim.run_steps(args.relax);
    before[k] = sim.stats();
  }
  const std::int64_t rounds = std::clamp<std::int64_t>(args.steps / 100, 1, 10);
  std::vector<double> wall(variants.size(), 0.0), write_seconds(variants.size(), 0.0);
  std::vector<std::int64_t> done(variants.size(), 0);
  std::vector<std::uintmax_t> frame_bytes(variants.size(), 0);
  for (std::int64_t round = 0; round < rounds; ++round)
    for (std::size_t turn = 0; turn < variants.size(); ++turn) {
      // Every other round in reverse: no variant always follows the same one (that alone
      // moves a variant measurably: docs/benchmarks-history.md).
      const std::size_t k = round % 2 == 0 ? turn : variants.size() - 1 - turn;
      const std::int64_t chunk = args.steps * (round + 1) / rounds - args.steps * round / rounds;
      Simulation& sim = *sims[k];
      const std::int64_t every_k = variants[k].output_every;
      const auto t0 = std::chrono::steady_clock::now();
      if (every_k == 0) {
        sim.run_steps(chunk);
        done[k] += chunk;
      } else {  // what a run loop does: step to the next output time, write a frame
        for (std::int64_t left = chunk; left > 0;) {
          const std::int64_t take = std::min(left, every_k - done[k] % every_k);
          sim.run_steps(take);
          done[k] += take;
          left -= take;
          if (done[k] % every_k == 0) {
            const auto tw = std::chrono::steady_clock::now();
            const std::filesystem::path frame = writers[k]->write(sim.particles(), sim.time());
            write_seconds[k] += seconds(tw);
            frame_bytes[k] = std::filesystem::file_size(frame);
          }
        }
      }
      wall[k] += seconds(t0);
    }
  std::vector<double> rate(variants.size(), 0.0);
  for (std::size_t k = 0; k < variants.size(); ++k)
    rate[k] = static_cast<double>(sims[k]->particles().size()) * static_cast<double>(args.steps) / wall[k];
  auto index_of = [&](const std::string& name) {
    for (std::size_t k = 0; k < variants.size(); ++k)
      if (variants[k].name == name) return k;
    return std::size_t{0};
  };
  std::ostringstream summary;
  for (std::size_t k = 0; k < variants.size(); ++k) {
    const Variant& v = variants[k];
    const Simulation& sim = *sims[k];
    const StepStats& s = sim.stats();
    const double n = static_cast<double>(sim.particles().size());
    char line[768];
    int len = std::snprintf(line, sizeof line,
                            "bench feature=%s threads=1 particles=%zu steps=%lld particle_steps_per_s=%.4g "
                            "ratio=%.3f touching_per_particle=%.2f",
                            v.name.c_str(), sim.particles().size(), static_cast<long long>(args.steps), rate[k],
                            rate[k] / rate[0], static_cast<double>(s.pairs_touching) / n);
    auto add = [&](const char* fmt, auto... values) {
      len += std::snprintf(line + len, sizeof line - static_cast<std::size_t>(len), fmt, values...);
    };
    if (!v.reference.empty()) add(" ratio_to_reference=%.3f", rate[k] / rate[index_of(v.reference)]);
    if (!v.bond_law.empty()) {
      add(" bonds=%zu bonds_broken=%zu bond_seconds_share=%.4f", sim.bonds().size(), s.bonds_broken,
          (s.bonds - before[k].bonds) / wall[k]);
      std::printf("feature=%s: %zu bonds (%.2f per particle), %zu broken, bond pass %.1f%% of the time (%.1f us/step)\n",
                  v.name.c_str(), sim.bonds().size(), 2.0 * static_cast<double>(sim.bonds().size()) / n,
                  s.bonds_broken, 100.0 * (s.bonds - before[k].bonds) / wall[k],
                  1e6 * (s.bonds - before[k].bonds) / static_cast<double>(args.steps));
    }
    if (v.tool != ToolCase::none) {
      add(" tool_contacts=%zu tool_candidates=%zu tool_seconds_share=%.4f", s.tool_touching, s.tool_candidates,
          (s.tools - before[k].tools) / wall[k]);
      std::printf("feature=%s: plate of %zu triangles, lower face at z = %.3f mm; %zu tool contacts, %zu (particle, "
                  "triangle) candidates, tool pass %.2f%% of the time (%.2f us/step)\n",
                  v.name.c_str(), sim.tools()[0].mesh.triangle_count(), 1e3 * sim.tools()[0].position.z(),
                  s.tool_touching, s.tool_candidates, 100.0 * (s.tools - before[k].tools) / wall[k],
                  1e6 * (s.tools - before[k].tools) / static_cast<double>(args.steps));
    }
    if (v.output_every > 0) {
      const std::size_t frames = writers[k]->frames();
      const double frame_s = frames > 0 ? write_seconds[k] / static_cast<double>(frames) : 0.0;
      const double steps_only = n * static_cast<double>(args.steps) / (wall[k] - write_seconds[k]);
      const double step_s = n / rate[0];  // the baseline's step
      add(" frames=%zu frame_ms=%.3f steps_only_ratio=%.3f", frames, 1e3 * frame_s, steps_only / rate[0]);
      std::printf("feature=%s: %zu particle frames of %.2f MB (VTK XML, %s), %.2f ms each = %.1f baseline steps; "
                  "%.1f%% of the time writing; the steps between frames run at %.4g particle-steps/s (%.3f of the "
                  "baseline)\n",
                  v.name.c_str(), frames, static_cast<double>(frame_bytes[k]) / 1e6, out_dir.c_str(), 1e3 * frame_s,
                  frame_s / step_s, 100.0 * write_seconds[k] / wall[k], steps_only, steps_only / rate[0]);
    }
    if (v.trimmed && v.tool == ToolCase::none)
      std::printf("feature=%s: the plate's site, lower face at z = %.3f mm (the median of %zu column tops): %zu of %zu "
                  "spheres kept\n",
                  v.name.c_str(), 1e3 * site.lower_face, site.columns, site.kept.size(), settled.size());
    summary << line << "\n";
  }
  std::error_code ec;
  std::filesystem::remove_all(out_dir, ec);
  std::fputs(summary.str().c_str(), stdout);
  std::printf("bench feature_plugins found=%zu loaded_for_baseline=%zu loaded_at_end=%zu baseline_mapped=%s "
              "loaded=%s\n",
              registry.discover().size(), loaded_for_baseline, registry.loaded().size(),
              join(mapped_for_baseline).c_str(), join(registry.loaded()).c_str());
}

/// The granular benchmarks' packing: `args.particles` spheres of 1 mm settled in a
/// 25 mm box of 5 plane walls (returned in `walls`). Settled once per process and
/// cached in args.cache (hex floats, exact) between runs.
ParticleStore settled_granular(const Args& args, PluginRegistry& registry, std::vector<Wall>& walls) {
  static std::optional<std::pair<ParticleStore, std::vector<Wall>>> memo;  // `all` settles once
  if (memo) {
    walls = memo->second;
    return memo->first;
  }
  const double side = 0.025;
  // Settle softened ice (E = 1e7 Pa) with a large step: settling the
  // real material at 1e-7 s would take far longer than the measurement. Then
  // stiffen it in stages (x3 each, step scaled with the Rayleigh step) so the overlaps
  // relax without blowing the packing apart.
  std::printf("settling %d spheres of 1 mm (ice, hertz_mindlin + epsd) in a %.0f mm box ...\n", args.particles,
              side * 1e3);
  const auto t_settle = std::chrono::steady_clock::now();
  ParticleStore state;
  {
    Simulation box(SimulationConfig{});
    fill_box(box, 0, side, ice());
    walls = box.walls();
  }
  const std::filesystem::path cache = args.cache / ("granular_" + std::to_string(args.particles) + ".txt");
  const bool cached = load_packing(cache, state, args.particles);
  if (cached) std::printf("  using the settled packing cached in %s\n", cache.c_str());
  const std::vector<double> stiffening{1e7, 3e7, 1e8, 3e8, 1e9, 3e9, ice().young};
  for (std::size_t stage = 0; stage < stiffening.size() && !cached; ++stage) {
    const double young = stiffening[stage];
    const double dt = 6e-6 * std::sqrt(stiffening[0] / young);  // 0.23 of the Rayleigh step
    Simulation sim(bench_config(0, dt));  // 0: OpenMP's default thread count
    Material m = ice();
    m.young = young;
    if (stage == 0) {
      fill_box(sim, args.particles, side, m);
    } else {
      sim.materials().add(m);
      sim.particles() = state;
      for (const auto& w : walls) sim.add_wall(w);
    }
    sim.set_contact_law(hertz(registry));
    const int chunks = stage == 0 ? 120 : 10;
    for (int chunk = 0; chunk < chunks; ++chunk) {
      sim.run_steps(500);
      if (chunk > 10 && sim.max_speed() < 0.01) break;
    }
    const StepStats& st = sim.stats();
    std::printf("  E = %.2g Pa, dt = %.2g s: %lld steps, max speed %.3g m/s, touching %.2f pairs/particle, "
                "%zu rebuilds (%.1f s), pairs %.1f s, walls %.1f s, integrate %.1f s\n",
                young, dt, static_cast<long long>(sim.step_count()), sim.max_speed(),
                static_cast<double>(st.pairs_touching) / static_cast<double>(sim.particles().size()), st.rebuilds,
                st.neighbor, st.pairs, st.walls, st.integrate);
    state = sim.particles();
    walls = sim.walls();
  }
  if (!cached) save_packing(cache, state);
  std::printf("settled in %.1f s\n", seconds(t_settle));
  memo.emplace(state, walls);
  return state;
}

/// The settled packing in its box, hertz_mindlin + epsd, at step dt (1e-12 s freezes it).
std::unique_ptr<Simulation> granular_simulation(int threads, const ParticleStore& settled, const std::vector<Wall>& walls,
                                                PluginRegistry& registry, double dt = 1e-7) {
  auto sim = std::make_unique<Simulation>(bench_config(threads, dt));
  sim->materials().add(ice());
  sim->particles() = settled;
  for (const auto& w : walls) sim->add_wall(w);
  sim->set_contact_law(hertz(registry));
  return sim;
}

/// Relaxes to the paper's step (untimed, it also warms the caches), then times `steps` steps;
/// returns the seconds. `before`: the statistics when the timing starts.
double timed_steps(Simulation& sim, const Args& args, StepStats* before = nullptr) {
  sim.run_steps(args.relax);
  if (before) *before = sim.stats();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run_steps(args.steps);
  return seconds(t0);
}

// What the machine gives `count` independent one-thread runs at once: the reference for one run on
// `count` threads (which can pass it a little: each thread then holds a share of the particles in
// its core's caches). On a virtual machine the cores can differ in speed and be shared with other
// guests, so the threads' speed-up over one thread is read against this rather than against count.
std::vector<double> side_by_side_rates(int count, const Args& args, const ParticleStore& settled,
                                       const std::vector<Wall>& walls, PluginRegistry& registry) {
  std::vector<std::unique_ptr<Simulation>> sims;
  for (int k = 0; k < count; ++k) sims.push_back(granular_simulation(1, settled, walls, registry));
  std::vector<double> rates(static_cast<std::size_t>(count), 0.0);
  std::vector<std::thread> runs;
  for (int k = 0; k < count; ++k)
    runs.emplace_back([&, k] {
      Simulation& sim = *sims[static_cast<std::size_t>(k)];
      const double wall = timed_steps(sim, args);
      rates[static_cast<std::size_t>(k)] =
          static_cast<double>(sim.particles().size()) * static_cast<double>(args.steps) / wall;
    });
  for (auto& run : runs) run.join();
  return rates;
}

/// One timed run of the settled packing on `threads` threads: prints what it measured, returns
/// particle-steps per second.
double granular_rate(int threads, const Args& args, const ParticleStore& settled, const std::vector<Wall>& walls,
                     PluginRegistry& registry) {
  const auto sim_owner = granular_simulation(threads, settled, walls, registry);
  Simulation& sim = *sim_owner;
  StepStats before;
  const double wall = timed_steps(sim, args, &before);
  const StepStats& s = sim.stats();
  const double n = static_cast<double>(sim.particles().size());
  const double rate = n * static_cast<double>(args.steps) / wall;
  const double phases = (s.neighbor - before.neighbor) + (s.pairs - before.pairs) + (s.walls - before.walls) +
                        (s.integrate - before.integrate);
  auto share = [&](double now, double then) { return 100.0 * (now - then) / phases; };
  std::printf(
      "threads=%d: %.3f s for %lld steps, %.3g particle-steps/s; rebuilds %zu; pairs listed %.2f/particle, "
      "touching %.2f/particle, wall contacts %zu\n  time share: neighbour %.1f%%, pairs %.1f%%, walls %.1f%%, "
      "integrate %.1f%% (untimed rest %.1f%%)\n",
      threads, wall, static_cast<long long>(args.steps), rate, s.rebuilds - before.rebuilds,
      static_cast<double>(s.pairs_listed) / n, static_cast<double>(s.pairs_touching) / n, s.wall_touching,
      share(s.neighbor, before.neighbor), share(s.pairs, before.pairs), share(s.walls, before.walls),
      share(s.integrate, before.integrate), 100.0 * (wall - phases) / wall);
  return rate;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// The figures printed with `format`, joined as join() does.
std::string joined_figures(const std::vector<double>& v, const char* format) {
  std::vector<std::string> items;
  for (double x : v) {
    char item[32];
    std::snprintf(item, sizeof item, format, x);
    items.emplace_back(item);
  }
  return join(items);
}

int run_granular(const Args& args, PluginRegistry& registry) {
  std::vector<Wall> walls;
  const ParticleStore settled = settled_granular(args, registry, walls);
  const int most_threads = *std::max_element(args.threads.begin(), args.threads.end());
  const bool side_by_side = most_threads > 1 && args.side_by_side;

  // Rounds of every thread count in turn (then the side-by-side runs), so that a slow spell of a
  // shared machine falls on all of them alike; the summary gives each one's median.
  std::vector<std::vector<double>> rates(args.threads.size());
  std::vector<double> side_totals, side_shares;
  for (int round = 1; round <= args.repeat; ++round) {
    if (args.repeat > 1) std::printf("round %d of %d\n", round, args.repeat);
    double most_threads_rate = 0.0;
    for (std::size_t k = 0; k < args.threads.size(); ++k) {
      rates[k].push_back(granular_rate(args.threads[k], args, settled, walls, registry));
      if (args.threads[k] == most_threads) most_threads_rate = rates[k].back();
    }
    if (side_by_side) {
      const std::vector<double> each = side_by_side_rates(most_threads, args, settled, walls, registry);
      double total = 0.0;
      for (double r : each) total += r;
      side_totals.push_back(total);
      side_shares.push_back(most_threads_rate / total);
      std::printf("side by side: %d one-thread runs at once, %s particle-steps/s, %.3g in all; %d threads in one "
                  "run reached %.0f%% of that\n",
                  most_threads, joined_figures(each, "%.4g").c_str(), total, most_threads, 100.0 * side_shares.back());
    }
  }
  std::ostringstream summary;
  const std::string runs = args.repeat > 1 ? " runs=" + std::to_string(args.repeat) : "";
  for (std::size_t k = 0; k < args.threads.size(); ++k) {
    if (args.repeat > 1)
      std::printf("threads=%d over %d rounds: median %.4g particle-steps/s (each: %s)\n", args.threads[k], args.repeat,
                  median(rates[k]), joined_figures(rates[k], "%.4g").c_str());
    summary << "bench granular threads=" << args.threads[k] << " particles=" << settled.size() << " steps=" << args.steps
            << runs << " particle_steps_per_s=" << median(rates[k]) << "\n";
  }
  if (side_by_side) {
    if (args.repeat > 1)
      std::printf("side by side over %d rounds: median %.4g particle-steps/s in all; %d threads reached %s of it\n",
                  args.repeat, median(side_totals), most_threads, joined_figures(side_shares, "%.2f").c_str());
    summary << "bench granular side_by_side=" << most_threads << " particles=" << settled.size()
            << " steps=" << args.steps << runs << " particle_steps_per_s=" << median(side_totals) << "\n";
  }
  std::fputs(summary.str().c_str(), stdout);
  if (args.which == "features") run_features(args, registry, settled, walls);
  return 0;
}

// The neighbour search's cost against the extent of the particles: the settled granular packing
// alone, then with one more sphere 0.1 m, 1 m, 10 m and 1 km above the box (a sphere a plow
// threw, one that rolled off an endless floor). With a grid over the particles' bounding box the
// far sphere coarsened every cell until the build was close to O(N^2); the hashed grid's cost
// follows the particle count. Rounds of every variant in turn, one thread, ratios to the packing
// alone of the same round.
int run_far(const Args& args, PluginRegistry& registry) {
  std::vector<Wall> walls;
  const ParticleStore settled = settled_granular(args, registry, walls);
  double top = 0.0, cx = 0.0, cy = 0.0;
  for (std::size_t i = 0; i < settled.size(); ++i) {
    top = std::max(top, settled.position[i].z());
    cx += settled.position[i].x() / static_cast<double>(settled.size());
    cy += settled.position[i].y() / static_cast<double>(settled.size());
  }
  const std::vector<double> distances{0.0, 0.1, 1.0, 10.0, 1000.0};  // 0: the packing alone
  std::vector<std::vector<double>> rates(distances.size());
  std::vector<std::size_t> rebuilds(distances.size(), 0);
  for (int round = 1; round <= args.repeat; ++round) {
    for (std::size_t k = 0; k < distances.size(); ++k) {
      auto sim = granular_simulation(1, settled, walls, registry);
      if (distances[k] > 0.0)
        sim->particles().add(Vec3(cx, cy, top + distances[k]), settled.radius[0], ice().density, 0);
      StepStats before;
      const double wall = timed_steps(*sim, args, &before);
      rates[k].push_back(static_cast<double>(sim->particles().size()) * static_cast<double>(args.steps) / wall);
      rebuilds[k] = sim->stats().rebuilds - before.rebuilds;
      std::printf("far sphere at %g m: %.4g particle-steps/s, %zu list builds (neighbour %.2f s of %.2f s)\n",
                  distances[k], rates[k].back(), rebuilds[k], sim->stats().neighbor - before.neighbor, wall);
    }
  }
  for (std::size_t k = 0; k < distances.size(); ++k)
    std::printf("bench far_sphere distance_m=%g threads=1 particles=%zu steps=%lld particle_steps_per_s=%.4g "
                "ratio=%.3f rebuilds=%zu\n",
                distances[k], settled.size() + (distances[k] > 0.0 ? 1 : 0), static_cast<long long>(args.steps),
                median(rates[k]), median(rates[k]) / median(rates[0]), rebuilds[k]);
  return 0;
}

// The cost of a mesh tool: the settled granular packing, frozen by a 1e-12 s step as
// in run_features, on one thread, with no tool, a 24 x 24 x 2 mm plate of 12 triangles
// resting on the packing's top, and the same plate with its lower face cut into
// about 100,000 triangles: the same particle contacts, 8,400 times the triangles.
// The requirement: the fine plate slows the step by at most 2x.
int run_tools(const Args& args, PluginRegistry& registry) {
  std::vector<Wall> walls;
  const ParticleStore packing = settled_granular(args, registry, walls);
  const double half = plate_half, thickness = plate_thickness;
  const PlateSite site = plate_site(packing);  // the plate's lower face at the top's median height
  const double lower_face = site.lower_face;
  const ParticleStore& settled = site.kept;
  struct Variant {
    std::string name;
    int n;  ///< lower face subdivision; 0: no tool
  };
  const std::vector<Variant> variants{{"none", 0}, {"plate12", 1}, {"plate100k", 224}};  // 2 x 224^2 = 100,352
  std::printf("tools: plate %.0f x %.0f x %.0f mm, lower face at z = %.3f mm (the median of %zu column tops); "
              "%zu of %zu spheres kept (those reaching at most 0.1 r above it)\n",
              2e3 * half, 2e3 * half, 1e3 * thickness, 1e3 * lower_face, site.columns, settled.size(),
              packing.size());
  // All variants are set up first, then timed in turns of steps / rounds steps each,
  // so that load from other jobs on a shared machine falls on every variant alike.
  const std::int64_t rounds = std::clamp<std::int64_t>(args.steps / 100, 1, 10);
  std::vector<std::unique_ptr<Simulation>> sims;
  std::vector<std::size_t> triangles(variants.size(), 0);
  std::vector<double> setup(variants.size(), 0.0), mesh_seconds(variants.size(), 0.0);
  std::vector<StepStats> before(variants.size());
  for (std::size_t k = 0; k < variants.size(); ++k) {
    const Variant& v = variants[k];
    auto& sim = *sims.emplace_back(granular_simulation(1, settled, walls, registry, 1e-12));
    if (v.n > 0) {
      const auto t_mesh = std::chrono::steady_clock::now();
      Tool tool = plate_tool(v.name, v.n, Vec3(0, 0, lower_face));
      triangles[k] = tool.mesh.triangle_count();
      sim.add_tool(std::move(tool));
      mesh_seconds[k] = seconds(t_mesh);
    }
    const auto t_setup = std::chrono::steady_clock::now();
    sim.run_steps(1);  // prepare(): the neighbour list, the mesh's grid and the tool's candidates
    setup[k] = seconds(t_setup);
    sim.run_steps(args.relax > 1 ? args.relax - 1 : 0);
    before[k] = sim.stats();
  }
  std::vector<double> wall(variants.size(), 0.0);
  for (std::int64_t round = 0; round < rounds; ++round)
    for (std::size_t k = 0; k < variants.size(); ++k) {
      const std::int64_t chunk = args.steps * (round + 1) / rounds - args.steps * round / rounds;
      const auto t0 = std::chrono::steady_clock::now();
      sims[k]->run_steps(chunk);
      wall[k] += seconds(t0);
    }
  std::vector<double> rate(variants.size(), 0.0);
  std::vector<double> tool_seconds(variants.size(), 0.0);  // the tool pass, per step
  std::vector<std::size_t> contacts(variants.size(), 0);
  std::ostringstream summary;
  for (std::size_t k = 0; k < variants.size(); ++k) {
    const Variant& v = variants[k];
    const Simulation& sim = *sims[k];
    const StepStats& s = sim.stats();
    const double n = static_cast<double>(sim.particles().size());
    rate[k] = n * static_cast<double>(args.steps) / wall[k];
    contacts[k] = s.tool_touching;
    const double tool_share = (s.tools - before[k].tools) / wall[k];
    tool_seconds[k] = (s.tools - before[k].tools) / static_cast<double>(args.steps);
    std::size_t near = 0;  // spheres whose centre is within r + skin of the lower face's plane
    if (!sim.tools().empty())
      for (std::size_t i = 0; i < settled.size(); ++i)
        near += settled.position[i].z() + settled.radius[i] + sim.config().skin > lower_face;
    std::printf("tool=%s: %zu triangles (mesh built in %.3f s), %.3f s for %lld steps in %lld turns, %.3g "
                "particle-steps/s; first step (set-up) %.3f s; %zu tool contacts, %zu (particle, triangle) "
                "candidates (%zu spheres within reach of the lower face), tool pass %.1f%% of the time "
                "(%.2f us/step), rebuilds %zu\n",
                v.name.c_str(), triangles[k], mesh_seconds[k], wall[k], static_cast<long long>(args.steps),
                static_cast<long long>(rounds), rate[k], setup[k], s.tool_touching, s.tool_candidates, near,
                100.0 * tool_share, 1e6 * tool_seconds[k], s.rebuilds - before[k].rebuilds);
    char line[512];
    std::snprintf(line, sizeof line,
                  "bench tool=%s threads=1 particles=%zu triangles=%zu steps=%lld particle_steps_per_s=%.4g "
                  "ratio=%.3f tool_contacts=%zu tool_seconds_share=%.4f\n",
                  v.name.c_str(), sim.particles().size(), triangles[k], static_cast<long long>(args.steps), rate[k],
                  rate[k] / rate[0], s.tool_touching, tool_share);
    summary << line;
  }
  std::fputs(summary.str().c_str(), stdout);
  if (contacts[1] != contacts[2])
    std::printf("WARNING: plate12 has %zu tool contacts and plate100k %zu: the slowdown compares different work\n",
                contacts[1], contacts[2]);
  if (contacts[1] == 0) std::printf("WARNING: the plate touches no particle: the slowdown measures no contact work\n");
  // The requirement: the step at most 2x slower with 100,000 triangles. tool_pass_ratio:
  // the tool pass alone, fine mesh over coarse.
  std::printf("bench tool_mesh_slowdown plate100k_vs_plate12=%.3f tool_pass_ratio=%.2f\n", rate[1] / rate[2],
              tool_seconds[1] > 0 ? tool_seconds[2] / tool_seconds[1] : 0.0);
  return 0;
}

// The paper's unconfined compression sample: a cylinder 40 mm across and 10 mm high
// of 1 mm ice spheres at 400 kg/m^3, bonded within 1.1 d (ratio 0.2, the paper's
// Eb = 90 GPa: kn = Eb / L, 2 MPa), between a floor and a plate moving down at 10 mm/s.
int run_bonded(const Args& args, PluginRegistry& registry) {
  const auto t_pack = std::chrono::steady_clock::now();
  PackingRequest request;
  request.region = PackingRegion::cylinder(Vec3::Zero(), 0.02 * args.bonded_scale, 0.01 * args.bonded_scale);
  request.diameter = 1e-3;
  request.target_density = 400;
  request.seed = 1;
  const PackingResult packing = generate_packing(request);
  std::printf("packed %zu spheres at %.1f kg/m^3 in %.1f s\n", packing.centres.size(), packing.achieved_density,
              seconds(t_pack));
  std::ostringstream summary;
  const int ranks = args.ranks ? args.ranks->size() : 1;
  for (int threads : args.threads) {
    SimulationConfig cfg = bench_config(threads);
    cfg.communicator = args.ranks;  // every rank builds the whole sample; the first step splits it
    Simulation sim(cfg);
    const Index mat = sim.materials().add(ice());
    std::vector<Index> all;
    for (const Vec3& x : packing.centres) all.push_back(sim.particles().add(x, packing.radius, 917, mat));
    BondParameters bond;
    bond.radius_ratio = 0.2;
    bond.young = 9e10;
    bond.normal_strength = bond.shear_strength = 2e6;
    sim.add_bonds(all, 1.1e-3, bond);
    sim.add_wall(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    Wall plate = plane("plate", Vec3(0, 0, 0.01 * args.bonded_scale), -Vec3::UnitZ());
    plate.velocity = Vec3(0, 0, -0.01);
    sim.add_wall(plate);
    sim.set_contact_law(hertz(registry));
    sim.set_bond_law(registry.create_bond("parallel_bond"));
    sim.run_steps(args.relax);
    const StepStats before = sim.stats();
    const auto t0 = std::chrono::steady_clock::now();
    sim.run_steps(args.steps);
    const double wall = seconds(t0);
    const StepStats& st = sim.stats();
    const double n = static_cast<double>(sim.particle_count());  // (over the ranks)
    const std::size_t bonds = sim.bond_count(), intact = sim.intact_bonds();
    const double local = static_cast<double>(sim.particles().size() - st.ghosts);
    const double rate = n * static_cast<double>(args.steps) / wall;
    const double halo = (st.halo - before.halo) / wall;
    std::printf("ranks=%d threads=%d: %.3f s for %lld steps, %.3g particle-steps/s; %zu bonds (%zu broken), bond pass "
                "%.0f%% of the time, halo %.1f%% (rank 0: %.0f own, %zu ghosts), pairs listed %.2f/particle, "
                "touching %.2f/particle\n",
                ranks, threads, wall, static_cast<long long>(args.steps), rate, bonds, bonds - intact,
                100.0 * (st.bonds - before.bonds) / wall, 100.0 * halo, local, st.ghosts,
                static_cast<double>(st.pairs_listed) / local, static_cast<double>(st.pairs_touching) / local);
    summary << "bench bonded ranks=" << ranks << " threads=" << threads << " particles=" << n << " bonds=" << bonds
            << " steps=" << args.steps << " particle_steps_per_s=" << rate << " halo_share=" << halo << "\n";
  }
  std::fputs(summary.str().c_str(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Under mpirun (an MPI build) the bonded benchmark runs over the ranks; rank 0 prints.
  std::shared_ptr<Communicator> ranks;
  if (built_with_mpi() && started_by_mpi_launcher()) {
    ranks = mpi_world(&argc, &argv);
    if (ranks->rank() != 0 && !std::freopen("/dev/null", "w", stdout)) return 1;
  }
  firn::app::prefer_passive_openmp_wait(argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress shows even when piped to a file
  Args args;
  const std::filesystem::path exe_dir = std::filesystem::canonical("/proc/self/exe").parent_path();
  args.plugins = exe_dir / "plugins";
  args.cache = exe_dir.parent_path() / "bench_cache";
  // The command line, as firn's (CLI11): a malformed number or an unknown word is bad usage,
  // exit status 2, with a message naming the option.
  CLI::App app{"Firn's kernel benchmarks: particle-steps per second of settled granular, bonded and tool "
               "scenes (docs/benchmarks.md). Measures, never asserts.",
               "firn-bench"};
  app.add_option("benchmark", args.which, "which: granular (default), bonded, tools, far, pour, sizes, all, features")
      ->check(CLI::IsMember({"granular", "bonded", "tools", "far", "pour", "sizes", "all", "features"}));
  app.add_option("--steps", args.steps, "timed steps of each run (default 20000)")->check(CLI::Range(1LL, 1000000000LL));
  app.add_option("--particles", args.particles, "spheres of the granular packing (default 10000)")
      ->check(CLI::Range(1, 100000000));
  app.add_option("--relax", args.relax, "untimed steps before timing (default 2000)")->check(CLI::Range(0LL, 1000000000LL));
  app.add_option("--threads", args.threads, "thread counts to time, comma-separated (default 1,2)")
      ->delimiter(',')
      ->type_name("N,N,...")
      ->check(CLI::Range(1, 4096));
  app.add_flag("!--no-side-by-side", args.side_by_side, "granular: do not time one-thread runs side by side too");
  app.add_option("--repeat", args.repeat, "granular: rounds of every thread count; the summary gives medians")
      ->check(CLI::Range(1, 1000));
  app.add_option("--bonded-scale", args.bonded_scale,
                 "bonded: the sample's size as a multiple of 40 x 10 mm (spheres grow as its cube; 4.6: a million)")
      ->check(CLI::Range(0.1, 100.0));
  app.add_option("--plugins", args.plugins, "the plugin folder (default: beside the program)")->type_name("DIR");
  app.add_option("--cache", args.cache, "where settled packings are kept between runs")->type_name("DIR");
  app.set_version_flag("--version", build_info().version);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  args.ranks = ranks;
  if (ranks && args.which != "bonded") {
    std::fprintf(stderr, "firn-bench: only the bonded benchmark runs over MPI ranks; start %s without mpirun\n",
                 args.which.c_str());
    return 2;
  }
  const BuildInfo info = build_info();
  std::printf("firn-bench %s, %s, OpenMP %s, up to %d threads, lane loops %s\n", info.version.c_str(),
              info.compiler.c_str(), info.openmp ? "on" : "off", info.max_threads, info.lane_loops.c_str());
  try {
    PluginRegistry registry({args.plugins});
    int rc = 0;
    if (args.which == "granular" || args.which == "all" || args.which == "features") rc |= run_granular(args, registry);
    if (args.which == "bonded" || args.which == "all") rc |= run_bonded(args, registry);
    if (args.which == "tools" || args.which == "all") rc |= run_tools(args, registry);
    if (args.which == "far" || args.which == "all") rc |= run_far(args, registry);
    if (args.which == "pour" || args.which == "all") rc |= firn::bench::run_pour(args.repeat, registry);
    if (args.which == "sizes" || args.which == "all") rc |= firn::bench::run_sizes(args.repeat, args.steps, registry);
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firn-bench: %s\n", e.what());
    return 1;
  }
}
