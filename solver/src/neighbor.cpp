#include <firn/neighbor.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>

#ifdef FIRN_WITH_OPENMP
#include <omp.h>
#endif

namespace firn {

namespace {

/// A hashed cell grid: cubic cells of side `cell` over all of space, each cell's particles in one
/// of `mask + 1` buckets (a power of two, about two a particle) by a hash of its integer
/// coordinates. Its size follows the particles, not their extent: a sphere thrown a kilometre
/// away costs one bucket entry, where a grid over the bounding box would coarsen every cell. Two
/// cells may share a bucket; the distance test drops what is not near. A periodic axis has a
/// whole number of cells (at least 3, each at least `cell` wide) across its period, and its cell
/// coordinates wrap around.
struct Grid {
  double cell;
  std::uint64_t mask;
  PeriodicBox periodic;
  std::int64_t count[3] = {0, 0, 0};  ///< cells across each periodic axis; 0: not periodic
  double width[3] = {0.0, 0.0, 0.0};  ///< their width
  std::uint64_t buckets() const { return mask + 1; }
  std::array<std::int64_t, 3> coord(const Vec3& x) const {
    std::array<std::int64_t, 3> c;
    for (int a = 0; a < 3; ++a) {
      if (count[a] > 0) {
        const double k = std::floor((x[a] - periodic.origin[a]) / width[a]);
        const std::int64_t whole = k >= -1e15 && k <= 1e15 ? static_cast<std::int64_t>(k) : 0;
        c[a] = ((whole % count[a]) + count[a]) % count[a];
        continue;
      }
      const double k = std::floor(x[a] / cell);
      // Far beyond any scene (or not a number: the watchdog stops such a run first), one cell.
      c[a] = k >= -1e15 && k <= 1e15 ? static_cast<std::int64_t>(k) : 0;
    }
    return c;
  }
  /// The cell coordinate `step` cells from c on axis a (around a periodic axis).
  std::int64_t neighbour(std::int64_t c, int a, std::int64_t step) const {
    std::int64_t k = c + step;
    if (count[a] > 0) k = k < 0 ? k + count[a] : k >= count[a] ? k - count[a] : k;
    return k;
  }
  std::uint64_t bucket(std::int64_t x, std::int64_t y, std::int64_t z) const {
    std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                      static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
                      static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull;
    h ^= h >> 31;
    return h & mask;
  }
};

/// A bounding box, and its longest side (0, 1, 2: x, y, z).
struct Box {
  Vec3 lo, hi;
  int longest_side() const {
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    return axis;
  }
};

/// The bounding box of position(0) .. position(count - 1) (count > 0).
template <class Position>
Box box_of(std::size_t count, const Position& position) {
  Box b{position(0), position(0)};
  for (std::size_t k = 1; k < count; ++k) {
    b.lo = b.lo.cwiseMin(position(k));
    b.hi = b.hi.cwiseMax(position(k));
  }
  return b;
}

/// The hashed grid for `particles` particles with cells `cell` wide (at least), wrapping around
/// the periodic axes; throws Error for a period under 3 cells.
Grid make_grid(std::size_t particles, double cell, const PeriodicBox& periodic) {
  std::uint64_t buckets = 64;
  while (buckets < 2 * static_cast<std::uint64_t>(particles)) buckets *= 2;
  Grid g{cell, buckets - 1, periodic};
  for (int a = 0; a < 3; ++a) {
    if (!periodic.periodic(a)) continue;
    const double across = std::floor(periodic.length[a] / cell);
    if (!(across >= 3.0)) {
      std::ostringstream o;
      o << "the periodic " << "xyz"[a] << " axis is " << periodic.length[a] << " m long, less than 3 times the "
        << "neighbour search's reach of " << cell << " m (the largest diameter plus the skin): widen the domain";
      throw Error(o.str());
    }
    g.count[a] = static_cast<std::int64_t>(std::min(across, 1e6));
    g.width[a] = periodic.length[a] / static_cast<double>(g.count[a]);
  }
  return g;
}

/// Counting sort of particles 0 .. n - 1 into `buckets` buckets (bucket_of(i)): bucket b's particles are
/// particles[start[b] .. start[b + 1]), in index order.
template <class BucketOf>
void sort_into_buckets(std::size_t n, std::size_t buckets, const BucketOf& bucket_of, std::vector<Index>& start,
                       std::vector<Index>& particles) {
  std::vector<std::uint64_t> bucket(n);
  start.assign(buckets + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    bucket[i] = bucket_of(i);
    ++start[static_cast<std::size_t>(bucket[i]) + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  particles.resize(n);
  std::vector<Index> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) particles[static_cast<std::size_t>(fill[bucket[i]]++)] = static_cast<Index>(i);
}

/// The pairs (i, j > i) of particles 0 .. n - 1, sorted by i then j: gather(i, mine) writes i's candidates
/// (each j > i within reach, in any order, repeats allowed) into mine[0, found) and returns found. Each
/// thread lists a contiguous range of i; concatenating in thread order gives the same list for any
/// thread count.
template <class Gather>
void list_pairs(std::size_t n, int threads, const Gather& gather, std::vector<Index>& first, std::vector<Index>& second) {
  int nthreads = 1;
#ifdef FIRN_WITH_OPENMP
  nthreads = threads > 0 ? threads : omp_get_max_threads();
#endif
  std::vector<std::vector<Index>> tf(static_cast<std::size_t>(nthreads)), ts(static_cast<std::size_t>(nthreads));
#pragma omp parallel num_threads(nthreads)
  {
    int t = 0;
#ifdef FIRN_WITH_OPENMP
    t = omp_get_thread_num();
#endif
    auto& lf = tf[static_cast<std::size_t>(t)];
    auto& ls = ts[static_cast<std::size_t>(t)];
    std::vector<Index> mine;
#pragma omp for schedule(static)
    for (std::size_t ii = 0; ii < n; ++ii) {
      std::size_t found = gather(ii, mine);
      std::sort(mine.begin(), mine.begin() + static_cast<std::ptrdiff_t>(found));
      // Two cells in one bucket (or a stencil wider than a period) list a particle twice.
      found = static_cast<std::size_t>(std::unique(mine.begin(), mine.begin() + static_cast<std::ptrdiff_t>(found)) -
                                       mine.begin());
      for (std::size_t q = 0; q < found; ++q) {
        lf.push_back(static_cast<Index>(ii));
        ls.push_back(mine[q]);
      }
    }
  }
  std::size_t total = 0;
  for (const auto& v : tf) total += v.size();
  first.reserve(total);
  second.reserve(total);
  for (int t = 0; t < nthreads; ++t) {
    first.insert(first.end(), tf[static_cast<std::size_t>(t)].begin(), tf[static_cast<std::size_t>(t)].end());
    second.insert(second.end(), ts[static_cast<std::size_t>(t)].begin(), ts[static_cast<std::size_t>(t)].end());
  }
}

}  // namespace

bool NeighborList::needs_rebuild(const ParticleStore& p) const {
  if (!built_for(p)) return true;
  const std::size_t n = p.size();
  int moved = 0;
#pragma omp parallel for reduction(| : moved) schedule(static) num_threads(threads > 0 ? threads : omp_get_max_threads())
  for (std::size_t i = 0; i < n; ++i) moved |= moved_too_far(i, p.position[i]);
  return moved != 0;
}

void NeighborList::build(const ParticleStore& p) {
  const std::size_t n = p.size();
  first.clear();
  second.clear();
  built_at_.assign(p.position.begin(), p.position.end());
  ++builds_;
  if (n == 0) return;
  const double rmax = *std::max_element(p.radius.begin(), p.radius.end());
  const double rmin = *std::min_element(p.radius.begin(), p.radius.end());
  if (rmax >= 2.0 * rmin) return build_by_size(p, rmin, rmax);
  const Grid g = make_grid(n, 2.0 * rmax + skin, periodic);
  const bool wraps = periodic.any();

  // The particles sorted into their cells' buckets.
  sort_into_buckets(
      n, static_cast<std::size_t>(g.buckets()),
      [&](std::size_t i) {
        const auto c = g.coord(p.position[i]);
        return g.bucket(c[0], c[1], c[2]);
      },
      cell_start_, cell_particles_);
  // Each particle looks into its own cell's bucket (for partners of higher index) and the 13
  // cells of the forward half of the 26 around it (lexicographically after its own, for every
  // partner): each pair of neighbouring cells is looked at once, from the cell before. A pair is
  // found from either of its particles, so it is written (lower, higher) and the pairs are then
  // sorted into the list's order: by first, then second, the same list for any thread count.
  static constexpr std::int64_t forward[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},  {-1, -1, 1},
                                                  {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},  {1, 0, 1},
                                                  {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
  int nthreads = 1;
#ifdef FIRN_WITH_OPENMP
  nthreads = threads > 0 ? threads : omp_get_max_threads();
#endif
  std::vector<std::vector<std::pair<Index, Index>>> found(static_cast<std::size_t>(nthreads));
#pragma omp parallel num_threads(nthreads)
  {
    int t = 0;
#ifdef FIRN_WITH_OPENMP
    t = omp_get_thread_num();
#endif
    auto& mine = found[static_cast<std::size_t>(t)];
#pragma omp for schedule(static)
    for (std::size_t ii = 0; ii < n; ++ii) {
      const Index i = static_cast<Index>(ii);
      const Vec3& xi = p.position[ii];
      const double ri = p.radius[ii];
      const auto c = g.coord(xi);
      const auto look = [&](std::uint64_t cell, bool own) {
        for (Index k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
          const Index j = cell_particles_[static_cast<std::size_t>(k)];
          if (own ? j <= i : j == i) continue;
          const double reach = ri + p.radius[static_cast<std::size_t>(j)] + skin;
          Vec3 d = p.position[static_cast<std::size_t>(j)] - xi;
          if (wraps) d = periodic.nearest_image(d);
          if (d.squaredNorm() < reach * reach) mine.emplace_back(std::min(i, j), std::max(i, j));
        }
      };
      look(g.bucket(c[0], c[1], c[2]), true);
      for (const auto& o : forward)
        look(g.bucket(g.neighbour(c[0], 0, o[0]), g.neighbour(c[1], 1, o[1]), g.neighbour(c[2], 2, o[2])), false);
    }
  }
  // Counting sort by first, then each first's partners sorted; cells sharing a bucket find a pair twice.
  std::vector<std::size_t> start(n + 1, 0);
  for (const auto& list : found)
    for (const auto& [a, b] : list) ++start[static_cast<std::size_t>(a) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<Index> partner(start[n]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (const auto& list : found)
      for (const auto& [a, b] : list) partner[fill[static_cast<std::size_t>(a)]++] = b;
  }
  first.reserve(partner.size());
  second.reserve(partner.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto b = partner.begin() + static_cast<std::ptrdiff_t>(start[i]), e = partner.begin() + static_cast<std::ptrdiff_t>(start[i + 1]);
    std::sort(b, e);
    for (auto it = b; it != e; ++it)
      if (it == b || *it != *(it - 1)) {
        first.push_back(static_cast<Index>(i));
        second.push_back(*it);
      }
  }
}

void NeighborList::build_by_size(const ParticleStore& p, double rmin, double rmax) {
  // Sizes 1:2 and more apart: one grid of the largest reach would give a small sphere the cells
  // of a large one, full of small ones (at 1:10 a thousand times its neighbours). So the spheres
  // go into levels by size, halving the radius from level to level (Ogarko and Luding's
  // hierarchical grid), each with cells of its own largest reach, and each sphere looks into
  // every level's cells within its reach of that level's largest sphere: 27 cells of its own and
  // coarser levels, more of the finer ones, where its neighbours are.
  const std::size_t n = p.size();
  const int levels = std::min(8, static_cast<int>(std::floor(std::log2(rmax / rmin))) + 1);
  std::vector<int> level_of(n);
  std::vector<double> level_rmax(static_cast<std::size_t>(levels), 0.0);
  std::vector<std::size_t> level_count(static_cast<std::size_t>(levels), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int l = std::clamp(static_cast<int>(std::floor(std::log2(rmax / p.radius[i]))), 0, levels - 1);
    level_of[i] = l;
    level_rmax[static_cast<std::size_t>(l)] = std::max(level_rmax[static_cast<std::size_t>(l)], p.radius[i]);
    ++level_count[static_cast<std::size_t>(l)];
  }
  std::vector<Grid> grids;
  std::vector<std::size_t> bucket_base(static_cast<std::size_t>(levels) + 1, 0);
  for (int l = 0; l < levels; ++l) {
    const std::size_t L = static_cast<std::size_t>(l);
    // An empty level gets a grid too (never looked into), of the largest reach: valid on any period.
    grids.push_back(make_grid(level_count[L], level_count[L] > 0 ? 2.0 * level_rmax[L] + skin : 2.0 * rmax + skin, periodic));
    bucket_base[L + 1] = bucket_base[L] + static_cast<std::size_t>(grids.back().buckets());
  }
  sort_into_buckets(
      n, bucket_base.back(),
      [&](std::size_t i) {
        const std::size_t L = static_cast<std::size_t>(level_of[i]);
        const auto c = grids[L].coord(p.position[i]);
        return bucket_base[L] + grids[L].bucket(c[0], c[1], c[2]);
      },
      cell_start_, cell_particles_);
  const bool wraps = periodic.any();
  list_pairs(
      n, threads,
      [&](std::size_t ii, std::vector<Index>& mine) {
        const Index i = static_cast<Index>(ii);
        const Vec3& xi = p.position[ii];
        const double ri = p.radius[ii];
        mine.clear();
        for (int l = 0; l < levels; ++l) {
          const std::size_t L = static_cast<std::size_t>(l);
          if (level_count[L] == 0) continue;
          const Grid& g = grids[L];
          const auto c = g.coord(xi);
          const auto s = static_cast<std::int64_t>(std::ceil((ri + level_rmax[L] + skin) / g.cell));
          for (std::int64_t dz = -s; dz <= s; ++dz)
            for (std::int64_t dy = -s; dy <= s; ++dy)
              for (std::int64_t dx = -s; dx <= s; ++dx) {
                const std::size_t cell =
                    bucket_base[L] + g.bucket(g.neighbour(c[0], 0, dx), g.neighbour(c[1], 1, dy), g.neighbour(c[2], 2, dz));
                for (Index k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
                  const Index j = cell_particles_[static_cast<std::size_t>(k)];
                  if (j <= i) continue;
                  const double reach = ri + p.radius[static_cast<std::size_t>(j)] + skin;
                  Vec3 d = p.position[static_cast<std::size_t>(j)] - xi;
                  if (wraps) d = periodic.nearest_image(d);
                  if (d.squaredNorm() < reach * reach) mine.push_back(j);
                }
              }
        }
        return mine.size();
      },
      first, second);
}

std::vector<std::pair<Index, Index>> NeighborList::brute_force(const ParticleStore& p, double skin,
                                                               const PeriodicBox& periodic) {
  std::vector<std::pair<Index, Index>> pairs;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double reach = p.radius[i] + p.radius[j] + skin;
      if (periodic.nearest_image(p.position[i] - p.position[j]).squaredNorm() < reach * reach)
        pairs.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
    }
  return pairs;
}

namespace {

// Orders [begin, end) by recursive bisection: halves at the median along the longest side of
// their bounding box, down to a few particles. Ties go by index, so the order is a function of
// the positions alone.
void bisect(Index* begin, Index* end, const ParticleStore& p) {
  constexpr std::ptrdiff_t leaf = 16;  // a few cache lines of each particle array: order within does not matter
  if (end - begin <= leaf) return;
  const int axis =
      box_of(static_cast<std::size_t>(end - begin), [&](std::size_t k) { return p.position[static_cast<std::size_t>(begin[k])]; })
          .longest_side();
  Index* mid = begin + (end - begin) / 2;
  std::nth_element(begin, mid, end, [&](Index a, Index b) {
    const double xa = p.position[static_cast<std::size_t>(a)][axis], xb = p.position[static_cast<std::size_t>(b)][axis];
    return xa < xb || (xa == xb && a < b);
  });
  bisect(begin, mid, p);
  bisect(mid, end, p);
}

}  // namespace

std::vector<Index> NeighborList::locality_order(const ParticleStore& p, double slab) {
  std::vector<Index> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  if (order.empty()) return order;
  const Box box = box_of(p.size(), [&](std::size_t k) { return p.position[k]; });
  const int axis = box.longest_side();
  const double lo = box.lo[axis], extent = box.hi[axis] - lo;
  // Slab numbers (at most 1e7 slabs: a sparse cloud gets thicker ones; a NaN position goes in the first).
  const double thickness = slab > 0.0 && extent / slab < 1e7 ? slab : extent / 1e7 + 1e-300;
  std::vector<std::uint32_t> in_slab(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double k = (p.position[i][axis] - lo) / thickness;
    in_slab[i] = k >= 0.0 && k < 1e7 ? static_cast<std::uint32_t>(k) : 0;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](Index a, Index b) { return in_slab[static_cast<std::size_t>(a)] < in_slab[static_cast<std::size_t>(b)]; });
  for (std::size_t k = 0; k < order.size();) {
    std::size_t end = k + 1;
    while (end < order.size() && in_slab[static_cast<std::size_t>(order[end])] == in_slab[static_cast<std::size_t>(order[k])]) ++end;
    bisect(order.data() + k, order.data() + end, p);
    k = end;
  }
  return order;
}

}  // namespace firn

namespace firn {

void NeighborList::restore(std::vector<Index> first_of_pairs, std::vector<Index> second_of_pairs,
                           std::vector<Vec3> built_at, std::size_t builds) {
  first = std::move(first_of_pairs);
  second = std::move(second_of_pairs);
  built_at_ = std::move(built_at);
  builds_ = builds;
}

double balanced_skin(double skin, std::size_t particles, std::size_t idle_pairs, double travel_per_step) {
  if (idle_pairs == 0) return std::numeric_limits<double>::infinity();
  return std::sqrt(2.0 * rebuild_cost_in_pair_tests * static_cast<double>(particles) * travel_per_step * skin /
                   static_cast<double>(idle_pairs));
}

}  // namespace firn
