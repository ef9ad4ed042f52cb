// Recursive coordinate bisection: all the groups of one level are cut at once, each cut found by
// bisecting its coordinate until the work below it is the group's share (one sum over the ranks
// per iteration for all the level's groups).
#include "partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace firn::detail {

int Partition::owner(const Vec3& x) const {
  int node = 0;
  while (nodes[static_cast<std::size_t>(node)].rank < 0) {
    const Cut& c = nodes[static_cast<std::size_t>(node)];
    node = x[c.axis] < c.at ? c.below : c.above;
  }
  return nodes[static_cast<std::size_t>(node)].rank;
}

double Partition::distance2(int q, const Vec3& x, const PeriodicBox* periodic) const {
  const Vec3& l = lo[static_cast<std::size_t>(q)];
  const Vec3& h = hi[static_cast<std::size_t>(q)];
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const auto gap = [&](double c) { return std::max({0.0, l[a] - c, c - h[a]}); };
    double d = gap(x[a]);
    if (periodic && periodic->periodic(a))
      d = std::min({d, gap(x[a] - periodic->length[a]), gap(x[a] + periodic->length[a])});
    d2 += d * d;
  }
  return d2;
}

Partition bisect(Communicator& comm, const std::vector<Vec3>& points, const std::vector<double>& weights) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr int iterations = 52;  // the cut to a double's precision within its box
  const int ranks = comm.size();
  Partition part;
  part.lo.assign(static_cast<std::size_t>(ranks), Vec3::Constant(-inf));
  part.hi.assign(static_cast<std::size_t>(ranks), Vec3::Constant(inf));
  struct Group {
    int node, first_rank, end_rank;
    Vec3 lo, hi;  // its region
  };
  part.nodes.push_back(Partition::Cut{});
  std::vector<Group> level{Group{0, 0, ranks, Vec3::Constant(-inf), Vec3::Constant(inf)}};
  std::vector<int> group_of(points.size(), 0);  // index into `level`, -1 once in a leaf
  while (!level.empty()) {
    std::vector<Group> splitting, next;
    std::vector<int> index_in_splitting(level.size(), -1);
    for (std::size_t g = 0; g < level.size(); ++g) {
      const Group& grp = level[g];
      if (grp.end_rank - grp.first_rank == 1) {
        part.nodes[static_cast<std::size_t>(grp.node)].rank = grp.first_rank;
        part.lo[static_cast<std::size_t>(grp.first_rank)] = grp.lo;
        part.hi[static_cast<std::size_t>(grp.first_rank)] = grp.hi;
      } else {
        index_in_splitting[g] = static_cast<int>(splitting.size());
        splitting.push_back(grp);
      }
    }
    for (int& g : group_of) g = g >= 0 ? index_in_splitting[static_cast<std::size_t>(g)] : -1;
    const std::size_t m = splitting.size();
    if (m == 0) break;
    // The box of each group's points (lows and negated highs in one minimum) and its work.
    std::vector<double> extreme(6 * m, inf), work(m, 0.0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (group_of[i] < 0) continue;
      const std::size_t g = static_cast<std::size_t>(group_of[i]);
      for (int a = 0; a < 3; ++a) {
        extreme[6 * g + static_cast<std::size_t>(a)] = std::min(extreme[6 * g + static_cast<std::size_t>(a)], points[i][a]);
        extreme[6 * g + 3 + static_cast<std::size_t>(a)] = std::min(extreme[6 * g + 3 + static_cast<std::size_t>(a)], -points[i][a]);
      }
      work[g] += weights[i];
    }
    comm.min(extreme.data(), static_cast<int>(extreme.size()));
    comm.sum(work.data(), static_cast<int>(m));
    std::vector<int> axis(m, 0);
    std::vector<double> low(m, 0.0), high(m, 0.0), share(m, 0.0);
    for (std::size_t g = 0; g < m; ++g) {
      double longest = -1.0;
      for (int a = 0; a < 3; ++a) {
        const double side = -extreme[6 * g + 3 + static_cast<std::size_t>(a)] - extreme[6 * g + static_cast<std::size_t>(a)];
        if (side > longest) {  // (an empty group: NaN-free -inf sides, axis 0)
          longest = side;
          axis[g] = a;
        }
      }
      low[g] = extreme[6 * g + static_cast<std::size_t>(axis[g])];
      high[g] = -extreme[6 * g + 3 + static_cast<std::size_t>(axis[g])];
      if (!(low[g] <= high[g])) low[g] = high[g] = 0.0;  // no points
      const Group& grp = splitting[g];
      const int half = (grp.end_rank - grp.first_rank) / 2;
      share[g] = work[g] * half / (grp.end_rank - grp.first_rank);
    }
    // Bisect each cut: below[g] is the work strictly below the candidate.
    std::vector<double> below(m);
    for (int it = 0; it < iterations; ++it) {
      std::fill(below.begin(), below.end(), 0.0);
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (group_of[i] < 0) continue;
        const std::size_t g = static_cast<std::size_t>(group_of[i]);
        if (points[i][axis[g]] < 0.5 * (low[g] + high[g])) below[g] += weights[i];
      }
      comm.sum(below.data(), static_cast<int>(m));
      for (std::size_t g = 0; g < m; ++g) {
        const double mid = 0.5 * (low[g] + high[g]);
        if (below[g] < share[g]) low[g] = mid; else high[g] = mid;
      }
    }
    // The plane of the last coordinate below the cut (c) goes to the nearer side of the share,
    // and the cut lies midway between it and its neighbouring coordinate on the other side: on a
    // lattice, where many particles share a coordinate, this halves the imbalance and the ghosts.
    // A group without points is cut inside its region.
    std::vector<double> at(m), plane(2 * m, -inf), above_cut(m, inf), below_plane(m, -inf), work_at(2 * m, 0.0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (group_of[i] < 0) continue;
      const std::size_t g = static_cast<std::size_t>(group_of[i]);
      const double x = points[i][axis[g]];
      if (x < high[g]) plane[g] = std::max(plane[g], x), work_at[g] += weights[i];
      else above_cut[g] = std::min(above_cut[g], x);
    }
    std::copy(above_cut.begin(), above_cut.end(), plane.begin() + static_cast<std::ptrdiff_t>(m));  // (negated: one max)
    for (std::size_t g = 0; g < m; ++g) plane[m + g] = -plane[m + g];
    comm.max(plane.data(), static_cast<int>(2 * m));
    comm.sum(work_at.data(), static_cast<int>(m));
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (group_of[i] < 0) continue;
      const std::size_t g = static_cast<std::size_t>(group_of[i]);
      const double x = points[i][axis[g]];
      if (x < plane[g]) below_plane[g] = std::max(below_plane[g], x), work_at[m + g] += weights[i];
    }
    comm.max(below_plane.data(), static_cast<int>(m));
    comm.sum(work_at.data() + m, static_cast<int>(m));
    for (std::size_t g = 0; g < m; ++g) {
      const double c = plane[g], above = -plane[m + g];  // the plane, and the next coordinate above the cut
      const double with_plane = work_at[g], without = work_at[m + g];
      if (!(c > -inf)) {  // no point below the cut: none in the group
        const Vec3 &rlo = splitting[g].lo, &rhi = splitting[g].hi;
        const int a = axis[g];
        at[g] = std::isfinite(rlo[a]) && std::isfinite(rhi[a]) ? 0.5 * (rlo[a] + rhi[a])
                : std::isfinite(rlo[a])                      ? rlo[a]
                : std::isfinite(rhi[a])                      ? rhi[a]
                                                             : 0.0;
      } else if (with_plane - share[g] <= share[g] - without) {
        at[g] = above < inf ? 0.5 * (c + above) : high[g];  // the plane below
      } else {
        at[g] = below_plane[g] > -inf ? 0.5 * (below_plane[g] + c) : c;  // the plane above
      }
      // (Midway between two adjacent doubles is one of them: keep the side chosen.)
      if (at[g] <= below_plane[g] || (with_plane - share[g] <= share[g] - without && at[g] <= c)) at[g] = high[g];
    }
    for (std::size_t g = 0; g < m; ++g) {
      const Group& grp = splitting[g];
      const int half = (grp.end_rank - grp.first_rank) / 2;
      const int below_node = static_cast<int>(part.nodes.size()), above_node = below_node + 1;
      part.nodes.push_back(Partition::Cut{});
      part.nodes.push_back(Partition::Cut{});
      Partition::Cut& cut = part.nodes[static_cast<std::size_t>(grp.node)];
      cut.axis = axis[g];
      cut.at = at[g];
      cut.below = below_node;
      cut.above = above_node;
      Group lower{below_node, grp.first_rank, grp.first_rank + half, grp.lo, grp.hi};
      Group upper{above_node, grp.first_rank + half, grp.end_rank, grp.lo, grp.hi};
      lower.hi[axis[g]] = at[g];
      upper.lo[axis[g]] = at[g];
      next.push_back(lower);
      next.push_back(upper);
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (group_of[i] < 0) continue;
      const std::size_t g = static_cast<std::size_t>(group_of[i]);
      group_of[i] = static_cast<int>(2 * g + (points[i][axis[g]] < at[g] ? 0 : 1));
    }
    level = std::move(next);
  }
  return part;
}

}  // namespace firn::detail
