// Firn's recursive coordinate bisection (solver/src/parallel/partition.cpp, detail::bisect) against
// Zoltan's RCB, RIB and HSFC on the same weighted point sets, all in one process: the load
// imbalance, the halo (the particles each part must be sent as ghosts), the time to partition and
// whether repeated calls agree. docs/benchmarks.md, "Partitioners: Firn's bisection against
// Zoltan", says how to build and run it and what it measured.
//
//   firn_partition_compare [--repeats N] [--sets slab,heap,plow,outlier,lattice]
//                          [--zoltan-param KEY=VALUE]...   every method and part count; a markdown table last
//   firn_partition_compare --check         (ctest) Firn's balance, determinism and owners, quickly
#include "parallel/partition.hpp"

#include <firn/communicator.hpp>

#include <mpi.h>
#include <zoltan.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using firn::Vec3;

constexpr double diameter = 1e-3;                 // 1 mm spheres
constexpr double radius = 0.5 * diameter;
constexpr double halo_reach = 2.4 * radius;      // Firn's ghosts: 2 r_max + skin (skin 0.2 mm)
constexpr double neighbour_reach = 2.2 * radius;  // a particle's work: 1 + its neighbours within this
// A simple cubic lattice at solid fraction 0.55: (pi/6) d^3 / a^3 = 0.55.
const double spacing = diameter * std::cbrt(firn::pi / 6.0 / 0.55);

// ---------------------------------------------------------------------------------------------
// Point sets: jittered lattices (a fixed seed, our own generator so that every platform makes the
// same points) filling a shape.

struct Rng {
  std::uint64_t s;
  double uniform() {  // splitmix64, then the top 53 bits as a double in [0, 1)
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

struct PointSet {
  std::string name, about;
  std::vector<Vec3> x;
  std::vector<double> w;
  std::vector<std::size_t> near_start, near;  // CSR: the points within halo_reach of each point
};

// Lattice sites in [lo, hi] where inside(x) holds, each moved by up to +-jitter/2 spacings per axis.
void fill(std::vector<Vec3>& out, const Vec3& lo, const Vec3& hi, double jitter, Rng& rng,
          const std::function<bool(const Vec3&)>& inside) {
  const int n[3] = {static_cast<int>((hi[0] - lo[0]) / spacing), static_cast<int>((hi[1] - lo[1]) / spacing),
                    static_cast<int>((hi[2] - lo[2]) / spacing)};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        Vec3 x = lo + spacing * Vec3(i + 0.5, j + 0.5, k + 0.5);
        if (!inside(x)) continue;
        if (jitter > 0.0)
          for (int a = 0; a < 3; ++a) x[a] += jitter * spacing * (rng.uniform() - 0.5);
        out.push_back(x);
      }
}

// Each point's neighbours within halo_reach (a hashed cell grid) and its work, 1 + the neighbours
// within neighbour_reach (the pairs of a settled packing; Firn counts 1 + pairs + bonds).
void neighbours_and_weights(PointSet& s) {
  const double cell = halo_reach;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  for (const Vec3& x : s.x) lo = lo.cwiseMin(x);
  const auto coord = [&](const Vec3& x, int a) { return static_cast<std::int64_t>(std::floor((x[a] - lo[a]) / cell)); };
  const auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::uint64_t>(i) | static_cast<std::uint64_t>(j) << 21 | static_cast<std::uint64_t>(k) << 42;
  };
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < s.x.size(); ++i) cells[key(coord(s.x[i], 0), coord(s.x[i], 1), coord(s.x[i], 2))].push_back(i);
  s.near_start.assign(1, 0);
  s.near.clear();
  s.w.assign(s.x.size(), 1.0);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const std::int64_t c[3] = {coord(s.x[i], 0), coord(s.x[i], 1), coord(s.x[i], 2)};
    for (std::int64_t dk = -1; dk <= 1; ++dk)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
        for (std::int64_t di = -1; di <= 1; ++di) {
          if (c[0] + di < 0 || c[1] + dj < 0 || c[2] + dk < 0) continue;
          const auto it = cells.find(key(c[0] + di, c[1] + dj, c[2] + dk));
          if (it == cells.end()) continue;
          for (std::size_t j : it->second) {
            if (j == i) continue;
            const double d2 = (s.x[j] - s.x[i]).squaredNorm();
            if (d2 < halo_reach * halo_reach) s.near.push_back(j);
            if (d2 < neighbour_reach * neighbour_reach) s.w[i] += 1.0;
          }
        }
    s.near_start.push_back(s.near.size());
  }
}

std::vector<PointSet> make_sets(bool check_only) {
  std::vector<PointSet> sets;
  Rng rng{20240611};
  const double mm = 1e-3;
  const auto any = [](const Vec3&) { return true; };
  {
    PointSet s{"slab", "jittered lattice, 100 x 100 x 20 mm", {}, {}, {}, {}};
    fill(s.x, Vec3::Zero(), Vec3(100 * mm, 100 * mm, 20 * mm), 0.3, rng, any);
    sets.push_back(std::move(s));
  }
  {
    // A cone at the angle of repose (30 degrees, base radius 60 mm) on a floor layer 3 mm thick.
    PointSet s{"heap", "cone 30 deg, base radius 60 mm, on a 3 mm floor 140 x 140 mm", {}, {}, {}, {}};
    const double floor = 3 * mm, base = 60 * mm, height = base * std::tan(firn::pi / 6.0);
    fill(s.x, Vec3(-70 * mm, -70 * mm, 0), Vec3(70 * mm, 70 * mm, floor + height), 0.3, rng, [&](const Vec3& x) {
      const double r = std::hypot(x[0], x[1]);
      return x[2] < floor || (r < base && x[2] - floor < height * (1.0 - r / base));
    });
    sets.push_back(std::move(s));
  }
  if (!check_only) {
    // A blade at x = 150 mm moving towards -x: the untouched layer (20 mm) ahead, a wedge rising to
    // 3 times its height (60 mm) at the blade over the last 40 mm, a scraped 2 mm layer behind.
    // The wedge's particles (moving, in contact with the tool) count 3 times the work.
    PointSet s{"plow", "200 x 50 mm: 20 mm layer, wedge to 60 mm at the blade (x 110-150 mm, work x3), 2 mm behind", {}, {}, {}, {}};
    const auto top = [&](double x) {
      if (x < 110 * mm) return 20 * mm;
      if (x < 150 * mm) return 20 * mm + (x - 110 * mm);  // 20 -> 60 mm over 40 mm
      return 2 * mm;
    };
    fill(s.x, Vec3::Zero(), Vec3(200 * mm, 50 * mm, 60 * mm), 0.3, rng, [&](const Vec3& x) { return x[2] < top(x[0]); });
    sets.push_back(std::move(s));
  }
  if (!check_only) {
    PointSet s{"outlier", "the slab and 30 spheres thrown up to 1 m above it", {}, {}, {}, {}};
    fill(s.x, Vec3::Zero(), Vec3(100 * mm, 100 * mm, 20 * mm), 0.3, rng, any);
    for (int k = 0; k < 30; ++k) {
      const double x = 100 * mm * rng.uniform(), y = 100 * mm * rng.uniform();
      s.x.emplace_back(x, y, 20 * mm + (1000 * mm - 20 * mm) * rng.uniform());
    }
    sets.push_back(std::move(s));
  }
  if (!check_only) {
    // Identical coordinates: the slab's lattice without jitter (planes of 2000 equal x, y or z).
    PointSet s{"lattice", "the slab's lattice unjittered (many equal coordinates)", {}, {}, {}, {}};
    fill(s.x, Vec3::Zero(), Vec3(100 * mm, 100 * mm, 20 * mm), 0.0, rng, any);
    sets.push_back(std::move(s));
  }
  for (PointSet& s : sets) {
    neighbours_and_weights(s);
    if (s.name == "plow")
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (s.x[i][0] >= 110 * mm && s.x[i][0] < 150 * mm) s.w[i] *= 3.0;
  }
  return sets;
}

// ---------------------------------------------------------------------------------------------
// The result of a partitioner: each point's part, and where the method has them, the parts'
// regions (a point within halo_reach of another part's region is that part's ghost).

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  double distance2(const Vec3& x) const {  // as Partition::distance2 (an empty box: infinite)
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double d = std::max({0.0, lo[a] - x[a], x[a] - hi[a]});
      d2 += d * d;
    }
    return d2;
  }
  bool holds(const Vec3& x) const {
    return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
  }
};

struct Result {
  std::vector<int> part;
  std::vector<Box> region;  // RCB's regions; empty for RIB and HSFC (their ghosts are below)
  // RIB, HSFC: the other parts whose regions meet the cube x +- halo_reach around each point
  // (Zoltan_LB_Box_PP_Assign), as CSR lists.
  std::vector<std::size_t> ghost_start;
  std::vector<int> ghost_part;
  std::vector<int> owner_by_position;  // the part a position look-up gives (Firn's owner(), Zoltan's Point_PP_Assign)
  double ms = 0.0, wall_ms = 0.0;  // medians over the calls: processor time, wall-clock time
  bool deterministic = true;
};

struct Method {
  std::string name;
  std::function<Result(const PointSet&, int parts, int repeats)> run;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
// The calling thread's processor time, so that other work on the machine counts less (both
// partitioners run in the calling thread), and the wall-clock time.
struct Clock {
  double cpu, wall;
  static Clock now() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return {1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec),
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count()};
  }
};

// ---- Firn: one process holds every point, so its sums, minima and maxima are the global ones.
class InProcess final : public firn::Communicator {
 public:
  explicit InProcess(int parts) : parts_(parts) {}
  int rank() const override { return 0; }
  int size() const override { return parts_; }
  void sum(double*, int) override {}
  void sum(std::uint64_t*, int) override {}
  void max(double*, int) override {}
  void min(double*, int) override {}
  std::vector<std::vector<char>> exchange(const std::vector<std::vector<char>>&) override {
    throw std::logic_error("InProcess: no exchange");
  }
  void exchange_with(const std::vector<int>&, const std::vector<std::vector<double>>&, const std::vector<int>&,
                     std::vector<std::vector<double>>&) override {
    throw std::logic_error("InProcess: no exchange");
  }
  void broadcast(std::vector<char>&) override { throw std::logic_error("InProcess: no broadcast"); }
  [[noreturn]] void abort(int) override { std::abort(); }

 private:
  int parts_;
};

Result run_firn(const PointSet& s, int parts, int repeats) {
  InProcess comm(parts);
  Result r;
  std::vector<double> cpu, wall;
  firn::detail::Partition partition;
  for (int k = 0; k < repeats; ++k) {
    const Clock t0 = Clock::now();
    partition = firn::detail::bisect(comm, s.x, s.w);
    std::vector<int> part(s.x.size());
    for (std::size_t i = 0; i < s.x.size(); ++i) part[i] = partition.owner(s.x[i]);
    const Clock t1 = Clock::now();
    cpu.push_back(t1.cpu - t0.cpu);
    wall.push_back(t1.wall - t0.wall);
    if (k > 0 && part != r.part) r.deterministic = false;
    r.part = std::move(part);
  }
  r.ms = median(cpu);
  r.wall_ms = median(wall);
  r.owner_by_position = r.part;  // Firn's assignment is owner(x) itself
  r.region.resize(static_cast<std::size_t>(parts));
  for (int q = 0; q < parts; ++q) r.region[static_cast<std::size_t>(q)] = Box{partition.lo[static_cast<std::size_t>(q)], partition.hi[static_cast<std::size_t>(q)]};
  return r;
}

// zoltan-integration: begin (the lines counted as what Zoltan's set-up needed)
// ---- Zoltan: the callbacks give it the points (ids are indices), their coordinates and work.
int zoltan_count(void* data, int* ierr) {
  *ierr = ZOLTAN_OK;
  return static_cast<int>(static_cast<const PointSet*>(data)->x.size());
}
void zoltan_objects(void* data, int, int, ZOLTAN_ID_PTR gids, ZOLTAN_ID_PTR lids, int, float* weights, int* ierr) {
  const PointSet& s = *static_cast<const PointSet*>(data);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    gids[i] = lids[i] = static_cast<ZOLTAN_ID_TYPE>(i);
    weights[i] = static_cast<float>(s.w[i]);
  }
  *ierr = ZOLTAN_OK;
}
int zoltan_dimensions(void*, int* ierr) {
  *ierr = ZOLTAN_OK;
  return 3;
}
void zoltan_coordinates(void* data, int, int, int n, ZOLTAN_ID_PTR, ZOLTAN_ID_PTR lids, int, double* xyz, int* ierr) {
  const PointSet& s = *static_cast<const PointSet*>(data);
  for (int k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) xyz[3 * k + a] = s.x[lids[k]][a];
  *ierr = ZOLTAN_OK;
}

// Parameters given on the command line (--zoltan-param KEY=VALUE), set after every other.
std::vector<std::pair<std::string, std::string>> zoltan_extra;

Result run_zoltan(const PointSet& s, int parts, int repeats, const std::vector<std::pair<std::string, std::string>>& params) {
  Zoltan_Struct* zz = Zoltan_Create(MPI_COMM_WORLD);
  const std::string n = std::to_string(parts);
  const std::vector<std::pair<std::string, std::string>> common = {
      {"DEBUG_LEVEL", "0"}, {"LB_APPROACH", "PARTITION"}, {"NUM_GID_ENTRIES", "1"}, {"NUM_LID_ENTRIES", "1"},
      {"OBJ_WEIGHT_DIM", "1"}, {"NUM_GLOBAL_PARTS", n}, {"NUM_LOCAL_PARTS", n},
      {"RETURN_LISTS", "PARTITION ASSIGNMENTS"}, {"IMBALANCE_TOL", "1.0"}, {"KEEP_CUTS", "1"},
      {"REMAP", "0"}, {"CHECK_GEOM", "0"}};
  using Params = std::vector<std::pair<std::string, std::string>>;
  for (const Params* list : {&common, &params, static_cast<const Params*>(&zoltan_extra)})
    for (const auto& [key, value] : *list)
      if (Zoltan_Set_Param(zz, key.c_str(), value.c_str()) != ZOLTAN_OK) throw std::runtime_error("Zoltan_Set_Param " + key);
  void* data = const_cast<PointSet*>(&s);
  Zoltan_Set_Num_Obj_Fn(zz, zoltan_count, data);
  Zoltan_Set_Obj_List_Fn(zz, zoltan_objects, data);
  Zoltan_Set_Num_Geom_Fn(zz, zoltan_dimensions, data);
  Zoltan_Set_Geom_Multi_Fn(zz, zoltan_coordinates, data);
  Result r;
  std::vector<double> cpu, wall;
  for (int k = 0; k < repeats; ++k) {
    int changes, gid_entries, lid_entries, imports, exports;
    ZOLTAN_ID_PTR import_gids, import_lids, export_gids, export_lids;
    int *import_procs, *import_parts, *export_procs, *export_parts;
    const Clock t0 = Clock::now();
    if (Zoltan_LB_Partition(zz, &changes, &gid_entries, &lid_entries, &imports, &import_gids, &import_lids,
                            &import_procs, &import_parts, &exports, &export_gids, &export_lids, &export_procs,
                            &export_parts) != ZOLTAN_OK)
      throw std::runtime_error("Zoltan_LB_Partition failed");
    std::vector<int> part(s.x.size(), -1);
    for (int e = 0; e < exports; ++e) part[export_lids[e]] = export_parts[e];  // every object is listed
    Zoltan_LB_Free_Part(&import_gids, &import_lids, &import_procs, &import_parts);
    Zoltan_LB_Free_Part(&export_gids, &export_lids, &export_procs, &export_parts);
    const Clock t1 = Clock::now();
    cpu.push_back(t1.cpu - t0.cpu);
    wall.push_back(t1.wall - t0.wall);
    if (k > 0 && part != r.part) r.deterministic = false;
    r.part = std::move(part);
  }
  r.ms = median(cpu);
  r.wall_ms = median(wall);
  r.owner_by_position.resize(s.x.size());
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    double x[3] = {s.x[i][0], s.x[i][1], s.x[i][2]};
    int proc;
    Zoltan_LB_Point_PP_Assign(zz, x, &proc, &r.owner_by_position[i]);
  }
  if (std::find(params.begin(), params.end(), std::pair<std::string, std::string>{"LB_METHOD", "RCB"}) != params.end()) {
    // The regions of the cuts.
    r.region.resize(static_cast<std::size_t>(parts));
    for (int q = 0; q < parts; ++q) {
      Box& b = r.region[static_cast<std::size_t>(q)];
      int ndim;
      Zoltan_RCB_Box(zz, q, &ndim, &b.lo[0], &b.lo[1], &b.lo[2], &b.hi[0], &b.hi[1], &b.hi[2]);
    }
  } else {
    // The parts a point's cube of reach meets: whom a point would be sent to as a ghost.
    std::vector<int> procs(static_cast<std::size_t>(parts)), found(static_cast<std::size_t>(parts));
    r.ghost_start.assign(1, 0);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const Vec3 lo = s.x[i].array() - halo_reach, hi = s.x[i].array() + halo_reach;
      int nprocs = 0, nfound = 0;
      Zoltan_LB_Box_PP_Assign(zz, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], procs.data(), &nprocs, found.data(), &nfound);
      for (int k = 0; k < nfound; ++k)
        if (found[static_cast<std::size_t>(k)] != r.part[i]) r.ghost_part.push_back(found[static_cast<std::size_t>(k)]);
      r.ghost_start.push_back(r.ghost_part.size());
    }
  }
  Zoltan_Destroy(&zz);
  return r;
}
// zoltan-integration: end

// ---------------------------------------------------------------------------------------------
// The measures.

struct Metrics {
  double imbalance = 0.0;
  // (point, other part) pairs within reach of that part's region: for RCB the distance (Firn's
  // rule, Partition::distance2); for RIB and HSFC Zoltan's box test of the cube x +- reach.
  long halo = 0, halo_max = 0;
  int neighbours_max = 0;       // the most parts one part sends ghosts to or receives them from
  long halo_cube = 0;           // RCB: the cube test (each axis within reach), as RIB's and HSFC's
  long halo_box = 0;            // the distance to each part's box of its points instead
  long halo_exact = 0;          // (point, other part) pairs with a point of that part within reach
  int empty = 0;                // parts without points
  bool regions_hold = true;     // every point lies in its part's region
  double owner_agrees = 1.0;    // the fraction of points whose part a position look-up gives
};

Metrics measure(const PointSet& s, const Result& r, int parts) {
  Metrics m;
  const std::size_t P = static_cast<std::size_t>(parts);
  std::vector<double> work(P, 0.0);
  std::vector<Box> box(P);
  std::vector<long> count(P, 0);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const std::size_t q = static_cast<std::size_t>(r.part[i]);
    work[q] += s.w[i];
    ++count[q];
    box[q].lo = box[q].lo.cwiseMin(s.x[i]);
    box[q].hi = box[q].hi.cwiseMax(s.x[i]);
  }
  double total = 0.0;
  for (double w : work) total += w;
  m.imbalance = *std::max_element(work.begin(), work.end()) / (total / parts);
  m.empty = static_cast<int>(std::count(count.begin(), count.end(), 0L));
  // ghost(i, q): whether point i goes to part q (not its own) as a ghost.
  const auto halo_against = [&](const auto& ghost, long& halo, long* halo_max, int* neighbours_max) {
    std::vector<long> received(P, 0);
    std::vector<char> link(P * P, 0);  // link[from * P + to]
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const std::size_t owner = static_cast<std::size_t>(r.part[i]);
      for (std::size_t q = 0; q < P; ++q)
        if (q != owner && ghost(i, q)) {
          ++received[q];
          link[owner * P + q] = 1;
        }
    }
    halo = 0;
    for (long v : received) halo += v;
    if (halo_max) *halo_max = *std::max_element(received.begin(), received.end());
    if (neighbours_max) {
      *neighbours_max = 0;
      for (std::size_t q = 0; q < P; ++q) {
        int n = 0;
        for (std::size_t o = 0; o < P; ++o) n += o != q && (link[o * P + q] || link[q * P + o]);
        *neighbours_max = std::max(*neighbours_max, n);
      }
    }
  };
  const auto within = [&](const std::vector<Box>& regions) {
    return [&](std::size_t i, std::size_t q) { return regions[q].distance2(s.x[i]) < halo_reach * halo_reach; };
  };
  if (!r.region.empty()) {
    halo_against(within(r.region), m.halo, &m.halo_max, &m.neighbours_max);
    halo_against([&](std::size_t i, std::size_t q) {
      const Box& b = r.region[q];
      for (int a = 0; a < 3; ++a)
        if (std::max(b.lo[a] - s.x[i][a], s.x[i][a] - b.hi[a]) >= halo_reach) return false;
      return true;
    }, m.halo_cube, nullptr, nullptr);
  } else {
    std::vector<char> listed(s.x.size() * P, 0);
    for (std::size_t i = 0; i < s.x.size(); ++i)
      for (std::size_t k = r.ghost_start[i]; k < r.ghost_start[i + 1]; ++k) listed[i * P + static_cast<std::size_t>(r.ghost_part[k])] = 1;
    halo_against([&](std::size_t i, std::size_t q) { return listed[i * P + q] != 0; }, m.halo, &m.halo_max, &m.neighbours_max);
    m.halo_cube = m.halo;
  }
  halo_against(within(box), m.halo_box, nullptr, nullptr);
  std::vector<int> seen;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    seen.clear();
    for (std::size_t k = s.near_start[i]; k < s.near_start[i + 1]; ++k) {
      const int q = r.part[s.near[k]];
      if (q != r.part[i] && std::find(seen.begin(), seen.end(), q) == seen.end()) seen.push_back(q);
    }
    m.halo_exact += static_cast<long>(seen.size());
  }
  if (!r.region.empty())
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (!r.region[static_cast<std::size_t>(r.part[i])].holds(s.x[i])) m.regions_hold = false;
  long agree = 0;
  for (std::size_t i = 0; i < s.x.size(); ++i) agree += r.owner_by_position[i] == r.part[i];
  m.owner_agrees = static_cast<double>(agree) / static_cast<double>(s.x.size());
  return m;
}

// Lines of code: neither blank nor only a comment, in [begin, end) of a file (markers: whole file).
int code_lines(const std::string& path, const std::string& begin = "", const std::string& end = "") {
  std::ifstream in(path);
  if (!in) return -1;
  std::string line;
  bool inside = begin.empty();
  int n = 0;
  while (std::getline(in, line)) {
    if (!begin.empty() && line.find(begin) != std::string::npos) inside = true;
    if (!end.empty() && line.find(end) != std::string::npos) inside = false;
    const auto first = line.find_first_not_of(" \t");
    if (inside && first != std::string::npos && line.compare(first, 2, "//") != 0) ++n;
  }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 7;
  bool check = false;
  std::string only;  // --sets a,b: those sets only
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--check") check = true;
    else if (arg == "--repeats" && a + 1 < argc) repeats = std::max(1, std::atoi(argv[++a]));
    else if (arg == "--sets" && a + 1 < argc) only.append(",").append(argv[++a]).append(",");
    else if (arg == "--zoltan-param" && a + 1 < argc && std::string(argv[a + 1]).find('=') != std::string::npos) {
      const std::string kv = argv[++a];
      zoltan_extra.emplace_back(kv.substr(0, kv.find('=')), kv.substr(kv.find('=') + 1));
    } else {
      std::fprintf(stderr, "usage: %s [--repeats N] [--sets slab,heap,...] [--zoltan-param KEY=VALUE]... [--check]\n", argv[0]);
      return 2;
    }
  }
  MPI_Init(&argc, &argv);
  float version = 0.0f;
  if (Zoltan_Initialize(argc, argv, &version) != ZOLTAN_OK) {
    std::fprintf(stderr, "Zoltan_Initialize failed\n");
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  const std::vector<std::pair<std::string, std::string>> rcb = {
      {"LB_METHOD", "RCB"}, {"RCB_REUSE", "0"}, {"RCB_RECTILINEAR_BLOCKS", "1"}, {"AVERAGE_CUTS", "1"}};
  std::vector<std::pair<std::string, std::string>> rcb_points_box = rcb;
  rcb_points_box.push_back({"RCB_RECOMPUTE_BOX", "1"});
  std::vector<Method> methods = {
      {"firn_rcb", run_firn},
      {"zoltan_rcb", [&](const PointSet& s, int p, int k) { return run_zoltan(s, p, k, rcb); }},
      {"zoltan_rcb_pbox", [&](const PointSet& s, int p, int k) { return run_zoltan(s, p, k, rcb_points_box); }},
      {"zoltan_rib", [](const PointSet& s, int p, int k) { return run_zoltan(s, p, k, {{"LB_METHOD", "RIB"}, {"AVERAGE_CUTS", "1"}}); }},
      {"zoltan_hsfc", [](const PointSet& s, int p, int k) { return run_zoltan(s, p, k, {{"LB_METHOD", "HSFC"}}); }},
  };
  if (check) methods.resize(2);
  const std::vector<int> part_counts = check ? std::vector<int>{2, 4, 8, 16} : std::vector<int>{2, 4, 8, 16, 32, 64, 128};
  std::vector<PointSet> sets = make_sets(check);
  if (!only.empty())
    std::erase_if(sets, [&](const PointSet& s) { return only.find("," + s.name + ",") == std::string::npos; });

  std::printf("# Firn detail::bisect against Zoltan %.2f (one process; halo reach %.2f mm; ms: the median over %d calls "
              "of the thread's processor time)\n",
              static_cast<double>(version), halo_reach * 1e3, check ? 3 : repeats);
  for (const auto& [key, value] : zoltan_extra) std::printf("# Zoltan parameter from the command line: %s=%s\n", key.c_str(), value.c_str());
  for (const PointSet& s : sets) {
    double w = 0.0;
    for (double v : s.w) w += v;
    std::printf("# set %s: %zu points, mean work %.2f; %s\n", s.name.c_str(), s.x.size(), w / static_cast<double>(s.x.size()), s.about.c_str());
  }
  struct Row {
    std::string set, method;
    int parts;
    Metrics m;
    Result r;
  };
  std::vector<Row> rows;
  int failures = 0;
  for (const PointSet& s : sets)
    for (int parts : part_counts)
      for (const Method& method : methods) {
        Result r = method.run(s, parts, check ? 3 : repeats);
        const Metrics m = measure(s, r, parts);
        std::printf("partition set=%s method=%s parts=%d imbalance=%.4f halo=%ld halo_max=%ld neighbours_max=%d "
                    "halo_cube=%ld halo_box=%ld halo_exact=%ld empty=%d ms=%.2f wall_ms=%.2f deterministic=%s regions_hold=%s "
                    "owner_by_position=%.4f\n",
                    s.name.c_str(), method.name.c_str(), parts, m.imbalance, m.halo, m.halo_max, m.neighbours_max,
                    m.halo_cube, m.halo_box, m.halo_exact, m.empty, r.ms, r.wall_ms, r.deterministic ? "yes" : "no",
                    m.regions_hold ? "yes" : "no", m.owner_agrees);
        std::fflush(stdout);
        if (check && method.name == "firn_rcb" &&
            !(m.imbalance <= 1.01 && r.deterministic && m.regions_hold && m.owner_agrees == 1.0 && m.empty == 0)) {
          std::printf("FAIL: firn_rcb on %s at %d parts\n", s.name.c_str(), parts);
          ++failures;
        }
        rows.push_back({s.name, method.name, parts, m, std::move(r)});
      }
  if (!check) {
    const std::string self = FIRN_PARTITION_COMPARE_SOURCE, dir = FIRN_PARTITION_SOURCE_DIR;
    const int firn_cpp = code_lines(dir + "/partition.cpp"), firn_hpp = code_lines(dir + "/partition.hpp");
    const int zoltan = code_lines(self, "zoltan-integration: begin", "zoltan-integration: end");
    std::printf("loc firn_partition_cpp=%d firn_partition_hpp=%d zoltan_setup=%d (code lines: not blank, not only a comment)\n",
                firn_cpp, firn_hpp, zoltan);
    std::printf("\n| set | parts | method | imbalance | halo | halo max | neighbours max | halo (cube) | halo (exact) | ms | same each call |\n");
    std::printf("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for (const Row& row : rows)
      std::printf("| %s | %d | %s | %.4f | %ld%s | %ld | %d | %ld | %ld | %.1f | %s |\n", row.set.c_str(), row.parts,
                  row.method.c_str(), row.m.imbalance, row.m.halo, row.r.region.empty() ? " (cube)" : "", row.m.halo_max,
                  row.m.neighbours_max, row.m.halo_cube, row.m.halo_exact, row.r.ms, row.r.deterministic ? "yes" : "no");
  } else {
    std::printf(failures ? "partition check: %d failures\n" : "partition check: passed\n", failures);
  }
  MPI_Finalize();
  return failures ? 1 : 0;
}
