// From a deposited packing to the target density: the contact graph, random removal that
// keeps it connected (never an articulation point), the largest component, and pairs_within.
#include <firn/packing.hpp>

#include "internal.hpp"

#include "../seeded_random.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

namespace firn {

using detail::density_text;
using detail::number_text;
using detail::vec_text;
using detail::check_deposition;

namespace {

using detail::Random;

/// Compressed adjacency of the pairs graph.
struct Graph {
  std::vector<std::size_t> start;  ///< neighbours of i: adjacent[start[i] .. start[i + 1])
  std::vector<Index> adjacent;
  std::size_t size() const { return start.size() - 1; }
};

Graph build_graph(std::size_t n, const std::vector<std::pair<Index, Index>>& pairs) {
  Graph g;
  g.start.assign(n + 1, 0);
  for (const auto& [i, j] : pairs) ++g.start[static_cast<std::size_t>(i) + 1], ++g.start[static_cast<std::size_t>(j) + 1];
  for (std::size_t i = 0; i < n; ++i) g.start[i + 1] += g.start[i];
  g.adjacent.resize(g.start[n]);
  std::vector<std::size_t> fill(g.start.begin(), g.start.end() - 1);
  for (const auto& [i, j] : pairs) {
    g.adjacent[fill[static_cast<std::size_t>(i)]++] = j;
    g.adjacent[fill[static_cast<std::size_t>(j)]++] = i;
  }
  return g;
}

/// Articulation points of the graph of the alive vertices (Tarjan, with an explicit stack).
std::vector<char> articulation_points(const Graph& g, const std::vector<char>& alive) {
  const std::size_t n = g.size();
  std::vector<char> cut(n, 0);
  std::vector<std::int64_t> discovered(n, -1), low(n, 0);
  std::vector<Index> parent(n, -1);
  struct Frame {
    Index vertex;
    std::size_t edge;
  };
  std::vector<Frame> stack;
  std::int64_t time = 0;
  for (std::size_t root = 0; root < n; ++root) {
    if (!alive[root] || discovered[root] >= 0) continue;
    discovered[root] = low[root] = time++;
    stack.push_back({static_cast<Index>(root), g.start[root]});
    int root_children = 0;
    while (!stack.empty()) {
      const auto v = static_cast<std::size_t>(stack.back().vertex);
      if (stack.back().edge < g.start[v + 1]) {
        const auto w = static_cast<std::size_t>(g.adjacent[stack.back().edge++]);
        if (!alive[w]) continue;
        if (discovered[w] < 0) {
          parent[w] = static_cast<Index>(v);
          discovered[w] = low[w] = time++;
          stack.push_back({static_cast<Index>(w), g.start[w]});
        } else if (static_cast<Index>(w) != parent[v]) {
          low[v] = std::min(low[v], discovered[w]);
        }
        continue;
      }
      stack.pop_back();
      if (parent[v] < 0) continue;
      const auto u = static_cast<std::size_t>(parent[v]);
      low[u] = std::min(low[u], low[v]);
      if (u == root) ++root_children;
      else if (low[v] >= discovered[u]) cut[u] = 1;
    }
    if (root_children > 1) cut[root] = 1;
  }
  return cut;
}

/// Breadth-first labels of the connected components of the alive vertices (-1: dead).
std::vector<Index> components(const Graph& g, const std::vector<char>& alive, Index& count) {
  std::vector<Index> label(g.size(), -1);
  std::vector<Index> queue;
  count = 0;
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (!alive[s] || label[s] >= 0) continue;
    label[s] = count;
    queue.assign(1, static_cast<Index>(s));
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const auto v = static_cast<std::size_t>(queue[head]);
      for (std::size_t e = g.start[v]; e < g.start[v + 1]; ++e) {
        const auto w = static_cast<std::size_t>(g.adjacent[e]);
        if (alive[w] && label[w] < 0) label[w] = count, queue.push_back(static_cast<Index>(w));
      }
    }
    ++count;
  }
  return label;
}

/// Random removal of vertices that keeps the alive graph connected, down to `keep`.
/// Each batch starts from exact articulation points (Tarjan); its first removal is
/// safe by them, every further one is checked locally: the removed vertex's
/// neighbours must still reach each other (a bounded search), which is exactly the
/// condition for the graph to stay connected. A vertex the search cannot decide
/// waits for the next batch.
class Removal {
 public:
  Removal(const Graph& g, std::vector<char>& alive, Random& random) : g_(g), alive_(alive), random_(random) {
    mark_.assign(g.size(), 0);
  }

  void down_to(std::size_t keep) {
    std::size_t alive_count = static_cast<std::size_t>(std::count(alive_.begin(), alive_.end(), 1));
    std::vector<Index> candidates;
    while (alive_count > keep) {
      const std::vector<char> cut = articulation_points(g_, alive_);
      candidates.clear();
      for (std::size_t i = 0; i < g_.size(); ++i)
        if (alive_[i] && !cut[i]) candidates.push_back(static_cast<Index>(i));
      for (std::size_t i = candidates.size(); i > 1; --i) std::swap(candidates[i - 1], candidates[random_.below(i)]);
      const std::size_t quota = std::min(alive_count - keep, std::max<std::size_t>(16, alive_count / 32));
      std::size_t removed = 0;
      for (const Index b : candidates) {
        if (removed == quota) break;
        if (removed == 0 || neighbours_stay_connected(b)) {
          alive_[static_cast<std::size_t>(b)] = 0;
          ++removed;
        }
      }
      if (removed == 0) throw std::logic_error("packing removal: no removable particle in a connected graph");
      alive_count -= removed;
    }
  }

  /// Several sizes: removes spheres (mass[i] each) at random as down_to does, never one that would
  /// take the total below `low`, until it is at most `high`; first only where `quota` (per size
  /// class, size_class[i]) is left, so that each class loses its share, then any. Returns the total left.
  double down_to_mass(const std::vector<double>& mass, double high, double low, const std::vector<int>& size_class,
                      std::vector<std::size_t> quota) {
    double total = 0.0;
    std::size_t alive_count = 0;
    for (std::size_t i = 0; i < g_.size(); ++i)
      if (alive_[i]) total += mass[i], ++alive_count;
    std::vector<Index> candidates;
    while (total > high) {
      const std::vector<char> cut = articulation_points(g_, alive_);
      candidates.clear();
      for (std::size_t i = 0; i < g_.size(); ++i)
        if (alive_[i] && !cut[i]) candidates.push_back(static_cast<Index>(i));
      for (std::size_t i = candidates.size(); i > 1; --i) std::swap(candidates[i - 1], candidates[random_.below(i)]);
      const std::size_t batch = std::max<std::size_t>(16, alive_count / 32);
      std::size_t removed = 0;
      const bool by_class = std::any_of(quota.begin(), quota.end(), [](std::size_t q) { return q > 0; });
      for (const Index b : candidates) {
        if (removed == batch || total <= high) break;
        const double m = mass[static_cast<std::size_t>(b)];
        std::size_t& left = quota[static_cast<std::size_t>(size_class[static_cast<std::size_t>(b)])];
        if (total - m < low || (by_class && left == 0)) continue;
        if (removed == 0 || neighbours_stay_connected(b)) {
          alive_[static_cast<std::size_t>(b)] = 0;
          total -= m;
          ++removed;
          if (left > 0) --left;
        }
      }
      if (removed == 0 && by_class) {  // the classes left with quota have no removable sphere
        std::fill(quota.begin(), quota.end(), 0);
        continue;
      }
      if (removed == 0) break;  // every removable sphere would overshoot: the caller checks the total
      alive_count -= removed;
    }
    return total;
  }

 private:
  bool neighbours_stay_connected(Index b) {
    const auto v = static_cast<std::size_t>(b);
    std::size_t open = 0;  // alive neighbours not reached yet
    Index first = -1;
    for (std::size_t e = g_.start[v]; e < g_.start[v + 1]; ++e)
      if (alive_[static_cast<std::size_t>(g_.adjacent[e])]) {
        ++open;
        if (first < 0) first = g_.adjacent[e];
      }
    if (open <= 1) return true;  // a leaf
    constexpr std::size_t budget = 512;
    ++stamp_;
    const std::uint32_t reached = stamp_;
    // Mark the neighbours as targets with a second stamp.
    const std::uint32_t target = ++stamp_;
    for (std::size_t e = g_.start[v]; e < g_.start[v + 1]; ++e)
      if (alive_[static_cast<std::size_t>(g_.adjacent[e])]) mark_[static_cast<std::size_t>(g_.adjacent[e])] = target;
    queue_.assign(1, first);
    mark_[static_cast<std::size_t>(first)] = reached;
    --open;
    for (std::size_t head = 0; head < queue_.size() && queue_.size() <= budget; ++head) {
      const auto x = static_cast<std::size_t>(queue_[head]);
      for (std::size_t e = g_.start[x]; e < g_.start[x + 1]; ++e) {
        const auto y = static_cast<std::size_t>(g_.adjacent[e]);
        if (y == v || !alive_[y] || mark_[y] == reached) continue;
        if (mark_[y] == target && --open == 0) return true;
        mark_[y] = reached;
        queue_.push_back(static_cast<Index>(y));
      }
    }
    return false;
  }

  const Graph& g_;
  std::vector<char>& alive_;
  Random& random_;
  std::vector<std::uint32_t> mark_;
  std::uint32_t stamp_ = 0;
  std::vector<Index> queue_;
};

}  // namespace

namespace {
/// A periodic packing: settled, in a box that spans each periodic axis (x, y) from the period's origin.
void check_periodic_packing(const PackingRequest& request) {
  const PeriodicBox& box = request.periodic;
  if (box.periodic(2))
    throw Error("a packing cannot be periodic along z, the direction it is settled in");
  if (request.method != PackingMethod::settling)
    throw Error("a packing periodic across x or y is made by settling: give method = \"settling\" (the deposition "
                "rolls spheres against walls)");
  if (request.region.kind != PackingRegion::Kind::box)
    throw Error("a packing periodic across x or y needs a box region spanning the period, not " +
                request.region.describe());
  for (int a = 0; a < 2; ++a) {
    if (!box.periodic(a)) continue;
    const double lo = request.region.min[a], hi = request.region.max[a], tolerance = 1e-9 * box.length[a];
    if (std::abs(lo - box.origin[a]) > tolerance || std::abs(hi - (box.origin[a] + box.length[a])) > tolerance)
      throw Error(std::string("the packing's region runs from ") + number_text(lo) + " to " + number_text(hi) +
                  " m on the periodic " + "xy"[a] + " axis, whose period runs from " + number_text(box.origin[a]) +
                  " to " + number_text(box.origin[a] + box.length[a]) + " m: across a periodic axis the region spans "
                  "the whole period");
  }
}
}  // namespace

namespace {
PackingResult generate_sized_packing(const PackingRequest& request);

/// The request's densities are positive, its bond distance at least touching.
void check_densities_and_bond_distance(const PackingRequest& request) {
  const auto positive = [](double x, const char* what, const char* unit) {
    if (!(x > 0) || !std::isfinite(x))
      throw Error(std::string(what) + " must be > 0, got " + number_text(x) + " " + unit);
  };
  positive(request.target_density, "target density", "kg/m3");
  positive(request.particle_density, "particle density", "kg/m3");
  if (!(request.bond_distance >= 1.0) || !std::isfinite(request.bond_distance))
    throw Error(std::string("bond distance must be >= 1 ") +
                (request.sizes.kind == SizeDistribution::Kind::single ? "diameter" : "(a multiple of Ri + Rj)") +
                " (touching spheres are neighbours), got " + number_text(request.bond_distance));
}
}  // namespace

PackingResult generate_packing(const PackingRequest& request) {
  check_densities_and_bond_distance(request);
  if (request.sizes.kind != SizeDistribution::Kind::single) return generate_sized_packing(request);

  check_deposition(request.region, request.diameter);
  const double volume = request.region.volume();
  const double mass = request.particle_density * pi * std::pow(request.diameter, 3) / 6.0;
  const double density_of = mass / volume;  // of one particle
  const double target = request.target_density;
  // Removal keeps the packing connected down to a single particle (every connected
  // graph of two or more vertices has two that are no articulation point), so the
  // lower limits are one particle and the 1% resolution of the particle count.
  const double wanted = target / density_of;
  if (target < density_of / 1.01)
    throw Error("target " + density_text(target) + " kg/m3 is below the lowest density reachable in this region, " +
                density_text(density_of) + " kg/m3 (a single particle of diameter " + number_text(request.diameter) +
                " m in " + request.region.describe() + ")");
  if (std::abs(std::round(wanted) - wanted) > 0.01 * wanted) {
    const double below = std::floor(wanted), above = below + 1;
    throw Error("target " + density_text(target) + " kg/m3 cannot be met within 1% in " + request.region.describe() +
                ": " + number_text(below) + " particles give " + density_text(below * density_of) + " kg/m3, " +
                number_text(above) + " give " + density_text(above * density_of) +
                " kg/m3; use a larger region or smaller particles");
  }

  PackingResult result;
  result.radius = request.diameter / 2;
  const bool settled = request.method == PackingMethod::settling;
  if (request.periodic.any()) check_periodic_packing(request);
  std::vector<Vec3> centres = settled ? settle_spheres(request.region, request.diameter, request.seed, request.periodic)
                                      : deposit_spheres(request.region, request.diameter, request.seed);
  result.deposited = centres.size();
  result.deposited_density = static_cast<double>(centres.size()) * density_of;
  result.deposited_solid_fraction = result.deposited_density / request.particle_density;
  if (result.deposited_density < 0.99 * target)
    throw Error("target " + density_text(target) + " kg/m3 is above the " + density_text(result.deposited_density) +
                " kg/m3 the " + (settled ? "settling" : "deposition") + " reached in this region (" +
                request.region.describe() + ", solid fraction " +
                number_text(std::round(result.deposited_solid_fraction * 1000) / 1000) +
                "; walls lower the density near them): lower the target, " +
                (settled ? "" : "settle the packing (method = \"settling\", denser), ") +
                "or use a larger region or smaller particles");

  const Graph graph =
      build_graph(centres.size(), pairs_within(centres, request.bond_distance * request.diameter, request.periodic));
  std::vector<char> alive(centres.size(), 1);
  // The deposited graph is connected but for rare loners (a sphere on the floor that
  // nothing touched): keep the largest component, the one first deposited on a tie.
  Index count = 0;
  std::vector<Index> label = components(graph, alive, count);
  if (count > 1) {
    std::vector<std::size_t> size(static_cast<std::size_t>(count), 0);
    for (const Index l : label)
      if (l >= 0) ++size[static_cast<std::size_t>(l)];
    const auto largest = static_cast<Index>(std::max_element(size.begin(), size.end()) - size.begin());
    for (std::size_t i = 0; i < centres.size(); ++i) alive[i] = label[i] == largest;
  }
  const auto connected = static_cast<std::size_t>(std::count(alive.begin(), alive.end(), 1));
  auto keep = static_cast<std::size_t>(std::llround(wanted));
  if (keep > connected) {
    if (static_cast<double>(connected) * density_of < 0.99 * target)
      throw Error("target " + density_text(target) + " kg/m3 is above the " +
                  density_text(static_cast<double>(connected) * density_of) +
                  " kg/m3 the connected part of the " + (settled ? "settling" : "deposition") +
                  " reached in this region (" + request.region.describe() +
                  ")");
    keep = connected;
  }
  // Removal draws from its own stream, so that the deposition does not shift it.
  Random random(request.seed ^ 0x9e3779b97f4a7c15ull);
  Removal(graph, alive, random).down_to(keep);

  label = components(graph, alive, count);
  if (count != 1) throw std::logic_error("packing removal left " + std::to_string(count) + " components");
  std::size_t neighbours = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (!alive[i]) continue;
    result.centres.push_back(centres[i]);
    for (std::size_t e = graph.start[i]; e < graph.start[i + 1]; ++e)
      neighbours += alive[static_cast<std::size_t>(graph.adjacent[e])] ? 1 : 0;
  }
  result.radii.assign(result.centres.size(), result.radius);
  result.removed = centres.size() - result.centres.size();
  result.achieved_density = static_cast<double>(result.centres.size()) * density_of;
  result.solid_fraction = result.achieved_density / request.particle_density;
  result.coordination_number = static_cast<double>(neighbours) / static_cast<double>(result.centres.size());
  return result;
}

namespace {

/// generate_packing for several sizes: settled (the deposition drops spheres of one size), then
/// removed at random down to the target mass, each sphere's connectivity distance bond_distance x
/// (Ri + Rj).
PackingResult generate_sized_packing(const PackingRequest& request) {
  request.sizes.validate();
  if (request.method != PackingMethod::settling)
    throw Error("spheres of several sizes are packed by settling: give method = \"settling\" (the deposition drops "
                "spheres of one size)");
  if (request.periodic.any()) check_periodic_packing(request);
  const double volume = request.region.volume(), target = request.target_density;
  const detail::SizedSpheres spheres =
      detail::settle_sized_spheres(request.region, request.sizes, request.seed, request.periodic);
  const std::size_t n = spheres.centres.size();
  std::vector<double> mass(n);
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = spheres.radii[i];
    mass[i] = request.particle_density * 4.0 / 3.0 * pi * r * r * r;
    total += mass[i];
  }
  PackingResult result;
  result.radius = 0.5 * request.sizes.largest();
  result.deposited = n;
  result.deposited_density = total / volume;
  result.deposited_solid_fraction = result.deposited_density / request.particle_density;
  if (result.deposited_density < 0.99 * target)
    throw Error("target " + density_text(target) + " kg/m3 is above the " + density_text(result.deposited_density) +
                " kg/m3 the settling reached in this region (" + request.region.describe() + ", solid fraction " +
                number_text(std::round(result.deposited_solid_fraction * 1000) / 1000) +
                "; walls lower the density near them): lower the target, or use a larger region or smaller particles");

  const Graph graph =
      build_graph(n, pairs_closer_than(spheres.centres, spheres.radii, request.bond_distance, request.periodic));
  // Every sphere is kept, also the small ones that rattle in the voids of large ones with no
  // neighbour within reach (snow grains that no bond will hold): dropping them, as one size drops
  // its rare loners, would take a share of the small sizes away. The removal keeps each group
  // of neighbours connected and removes at random among the rest, so the sizes keep their shares.
  std::vector<char> alive(n, 1);
  // Each size class (the listed diameters; a lognormal's in 16 bins of ln D) loses the same share
  // by number, so the removal keeps the mass fractions (a large sphere that small ones hang on is
  // an articulation point, and a removal blind to size would take mostly small ones).
  std::vector<int> size_class(n, 0);
  constexpr int bins = 16;
  const double ln_lo = std::log(0.5 * request.sizes.smallest()), ln_hi = std::log(0.5 * request.sizes.largest());
  for (std::size_t i = 0; i < n; ++i)
    size_class[i] = ln_hi > ln_lo ? std::clamp(static_cast<int>((std::log(spheres.radii[i]) - ln_lo) / (ln_hi - ln_lo) * bins), 0, bins - 1) : 0;
  std::vector<std::size_t> in_class(bins, 0), quota(bins, 0);
  for (const int c : size_class) ++in_class[static_cast<std::size_t>(c)];
  const double share_removed = std::max(0.0, 1.0 - target * volume / total);
  for (int c = 0; c < bins; ++c)
    quota[static_cast<std::size_t>(c)] = static_cast<std::size_t>(std::floor(share_removed * static_cast<double>(in_class[static_cast<std::size_t>(c)])));
  // Aim at the target within half a percent either way, so that the 1 % holds with room.
  Random random(request.seed ^ 0x9e3779b97f4a7c15ull);
  const double left = Removal(graph, alive, random)
                          .down_to_mass(mass, 1.005 * target * volume, 0.995 * target * volume, size_class, quota);
  const double achieved = left / volume;
  if (std::abs(achieved - target) > 0.01 * target)
    throw Error("target " + density_text(target) + " kg/m3 cannot be met within 1% with these sizes in " +
                request.region.describe() + ": the removal stopped at " + density_text(achieved) +
                " kg/m3; use a larger region or smaller particles");
  std::size_t neighbours = 0;
  double solid = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!alive[i]) continue;
    result.centres.push_back(spheres.centres[i]);
    result.radii.push_back(spheres.radii[i]);
    solid += mass[i];
    for (std::size_t e = graph.start[i]; e < graph.start[i + 1]; ++e)
      neighbours += alive[static_cast<std::size_t>(graph.adjacent[e])] ? 1 : 0;
  }
  result.removed = n - result.centres.size();
  result.achieved_density = solid / volume;
  result.solid_fraction = result.achieved_density / request.particle_density;
  result.coordination_number = static_cast<double>(neighbours) / static_cast<double>(result.centres.size());
  return result;
}

std::vector<std::pair<Index, Index>> pairs_in_space(const std::vector<Vec3>& centres, double distance);

}  // namespace

std::vector<std::pair<Index, Index>> pairs_closer_than(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                                                       double factor, const PeriodicBox& periodic) {
  return pairs_reaching(centres, radii, factor, 0.0, periodic);
}

std::vector<std::pair<Index, Index>> pairs_reaching(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                                                    double factor, double extra, const PeriodicBox& periodic) {
  if (radii.size() != centres.size()) throw Error("pairs_reaching: one radius per centre");
  if (radii.empty()) return {};
  const double largest = *std::max_element(radii.begin(), radii.end());
  const double smallest = *std::min_element(radii.begin(), radii.end());
  const auto reach = [&](std::size_t i, std::size_t j) { return factor * (radii[i] + radii[j]) + extra; };
  const auto close = [&](std::size_t i, std::size_t j) {
    const double limit = reach(i, j);
    return periodic.nearest_image(centres[i] - centres[j]).squaredNorm() < limit * limit * (1.0 + 2e-9);
  };
  std::vector<std::pair<Index, Index>> pairs;
  if (smallest == largest || periodic.any()) {
    // One size (or images across periodic faces): one reach for all, then each pair's own.
    for (const auto& [i, j] : pairs_within(centres, factor * 2.0 * largest + extra, periodic))
      if (smallest == largest || close(static_cast<std::size_t>(i), static_cast<std::size_t>(j))) pairs.emplace_back(i, j);
    return pairs;
  }
  // Several sizes: cells of the smallest pair's reach, and each sphere looks for the partners no
  // larger than itself, within its own reach, so that a small sphere looks into 27 cells, not into
  // the cells a large one's reach spans.
  const double edge = factor * 2.0 * smallest + extra;
  Vec3 lo = centres.front(), hi = centres.front();
  for (const Vec3& x : centres) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const Vec3 span = (hi - lo) / edge;
  const std::int64_t nx = static_cast<std::int64_t>(span.x()) + 1, ny = static_cast<std::int64_t>(span.y()) + 1,
                     nz = static_cast<std::int64_t>(span.z()) + 1;
  if (static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz) > 64.0 * static_cast<double>(centres.size()) + 4096.0) {
    for (const auto& [i, j] : pairs_within(centres, factor * 2.0 * largest + extra))  // scattered spheres
      if (close(static_cast<std::size_t>(i), static_cast<std::size_t>(j))) pairs.emplace_back(i, j);
    return pairs;
  }
  const auto axis = [&](double x, double origin, std::int64_t n) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>((x - origin) / edge), 0, n - 1);
  };
  const std::size_t count = centres.size();
  std::vector<std::size_t> cell(count), start(static_cast<std::size_t>(nx * ny * nz) + 1, 0), order(count);
  for (std::size_t i = 0; i < count; ++i) {
    cell[i] = static_cast<std::size_t>((axis(centres[i].z(), lo.z(), nz) * ny + axis(centres[i].y(), lo.y(), ny)) * nx +
                                       axis(centres[i].x(), lo.x(), nx));
    ++start[cell[i] + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < count; ++i) order[fill[cell[i]]++] = i;
  }
  for (std::size_t i = 0; i < count; ++i) {
    const double r = factor * 2.0 * radii[i] + extra;  // the farthest a partner no larger reaches
    const Vec3 a = centres[i] - Vec3::Constant(r), b = centres[i] + Vec3::Constant(r);
    for (std::int64_t z = axis(a.z(), lo.z(), nz); z <= axis(b.z(), lo.z(), nz); ++z)
      for (std::int64_t y = axis(a.y(), lo.y(), ny); y <= axis(b.y(), lo.y(), ny); ++y)
        for (std::int64_t x = axis(a.x(), lo.x(), nx); x <= axis(b.x(), lo.x(), nx); ++x) {
          const auto c = static_cast<std::size_t>((z * ny + y) * nx + x);
          for (std::size_t q = start[c]; q < start[c + 1]; ++q) {
            const std::size_t j = order[q];
            // Each pair once: from the larger sphere, or from the lower index between equals.
            if (radii[j] > radii[i] || (radii[j] == radii[i] && j <= i)) continue;
            if (close(i, j)) pairs.emplace_back(static_cast<Index>(std::min(i, j)), static_cast<Index>(std::max(i, j)));
          }
        }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

std::vector<std::pair<Index, Index>> pairs_within(const std::vector<Vec3>& centres, double distance,
                                                  const PeriodicBox& periodic) {
  if (!periodic.any()) return pairs_in_space(centres, distance);
  for (int a = 0; a < 3; ++a)
    if (periodic.periodic(a) && periodic.length[a] < 3.0 * distance)
      throw Error("pairs_within: a period of " + number_text(periodic.length[a]) + " m is under 3 x " +
                  number_text(distance) + " m");
  // The centres near a periodic face get images beyond the opposite one; the pairs among all of
  // them, mapped back to the originals, are the pairs between nearest images.
  std::vector<Vec3> points = centres;
  std::vector<Index> original(centres.size());
  std::iota(original.begin(), original.end(), 0);
  for (int a = 0; a < 3; ++a) {
    if (!periodic.periodic(a)) continue;
    const double lo = periodic.origin[a], hi = lo + periodic.length[a];
    const std::size_t so_far = points.size();  // the images of earlier axes get images too (corners)
    for (std::size_t k = 0; k < so_far; ++k) {
      Vec3 image = points[k];
      if (points[k][a] < lo + distance) {
        image[a] += periodic.length[a];
      } else if (points[k][a] > hi - distance) {
        image[a] -= periodic.length[a];
      } else {
        continue;
      }
      points.push_back(image);
      original.push_back(original[k]);
    }
  }
  std::vector<std::pair<Index, Index>> pairs;
  for (const auto& [a, b] : pairs_in_space(points, distance)) {
    Index i = original[static_cast<std::size_t>(a)], j = original[static_cast<std::size_t>(b)];
    if (i == j) continue;
    if (i > j) std::swap(i, j);
    pairs.emplace_back(i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

namespace {
std::vector<std::pair<Index, Index>> pairs_in_space(const std::vector<Vec3>& centres, double distance) {
  std::vector<std::pair<Index, Index>> pairs;
  if (centres.empty() || !(distance > 0)) return pairs;
  if (centres.size() > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    throw Error("pairs_within: too many points");
  const double limit2 = distance * distance * (1.0 + 2e-9);
  // A dense grid of cells of edge `distance` over the points' bounds, filled by a counting
  // sort, when it has not many more cells than points (a packing); each point looks in the
  // 27 cells around its own.
  Vec3 lo = centres.front(), hi = centres.front();
  for (const Vec3& x : centres) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const Vec3 span = (hi - lo) / distance;
  if ((span.array() < 1e6).all()) {
    const std::int64_t nx = static_cast<std::int64_t>(span.x()) + 1, ny = static_cast<std::int64_t>(span.y()) + 1,
                       nz = static_cast<std::int64_t>(span.z()) + 1;
    if (static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz) <=
        4.0 * static_cast<double>(centres.size()) + 64.0) {
      const auto axis = [&](double x, double origin, std::int64_t n) {
        return std::clamp<std::int64_t>(static_cast<std::int64_t>((x - origin) / distance), 0, n - 1);
      };
      const std::size_t count = centres.size();
      std::vector<std::int64_t> cx(count), cy(count), cz(count);
      std::vector<std::size_t> start(static_cast<std::size_t>(nx * ny * nz) + 1, 0), order(count);
      for (std::size_t i = 0; i < count; ++i) {
        cx[i] = axis(centres[i].x(), lo.x(), nx);
        cy[i] = axis(centres[i].y(), lo.y(), ny);
        cz[i] = axis(centres[i].z(), lo.z(), nz);
        ++start[static_cast<std::size_t>((cz[i] * ny + cy[i]) * nx + cx[i]) + 1];
      }
      std::partial_sum(start.begin(), start.end(), start.begin());
      {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::size_t i = 0; i < count; ++i)
          order[fill[static_cast<std::size_t>((cz[i] * ny + cy[i]) * nx + cx[i])]++] = i;
      }
      for (std::size_t i = 0; i < count; ++i) {
        const std::size_t first = pairs.size();
        for (std::int64_t z = std::max<std::int64_t>(cz[i] - 1, 0); z <= std::min(cz[i] + 1, nz - 1); ++z)
          for (std::int64_t y = std::max<std::int64_t>(cy[i] - 1, 0); y <= std::min(cy[i] + 1, ny - 1); ++y)
            for (std::int64_t x = std::max<std::int64_t>(cx[i] - 1, 0); x <= std::min(cx[i] + 1, nx - 1); ++x) {
              const auto c = static_cast<std::size_t>((z * ny + y) * nx + x);
              for (std::size_t q = start[c]; q < start[c + 1]; ++q) {
                const std::size_t j = order[q];
                if (j > i && (centres[i] - centres[j]).squaredNorm() < limit2)
                  pairs.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
              }
            }
        std::sort(pairs.begin() + static_cast<std::ptrdiff_t>(first), pairs.end());
      }
      return pairs;
    }
  }
  // Scattered points: sort by cell key, then look up the 27 cells around each point.
  using Key = std::array<std::int64_t, 3>;
  const auto key_of = [&](const Vec3& x) {
    return Key{static_cast<std::int64_t>(std::floor(x.x() / distance)), static_cast<std::int64_t>(std::floor(x.y() / distance)),
               static_cast<std::int64_t>(std::floor(x.z() / distance))};
  };
  std::vector<std::pair<Key, Index>> cells(centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i) cells[i] = {key_of(centres[i]), static_cast<Index>(i)};
  std::sort(cells.begin(), cells.end());
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Key k = key_of(centres[i]);
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const Key n{k[0] + dx, k[1] + dy, k[2] + dz};
          auto it = std::lower_bound(cells.begin(), cells.end(), std::pair<Key, Index>{n, -1});
          for (; it != cells.end() && it->first == n; ++it) {
            const auto j = static_cast<std::size_t>(it->second);
            if (j > i && (centres[i] - centres[j]).squaredNorm() < limit2)
              pairs.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
          }
        }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}
}  // namespace

}  // namespace firn
