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
    for (std::size_t g = 0; g < m; ++g) {
      const Group& grp = splitting[g];
      const int half = (grp.end_rank - grp.first_rank) / 2;
      const double at = high[g];
      const int below_node = static_cast<int>(part.nodes.size()), above_node = below_node + 1;
      part.nodes.push_back(Partition::Cut{});
      part.nodes.push_back(Partition::Cut{});
      Partition::Cut& cut = part.nodes[static_cast<std::size_t>(grp.node)];
      cut.axis = axis[g];
      cut.at = at;
      cut.below = below_node;
      cut.above = above_node;
      Group lower{below_node, grp.first_rank, grp.first_rank + half, grp.lo, grp.hi};
      Group upper{above_node, grp.first_rank + half, grp.end_rank, grp.lo, grp.hi};
      lower.hi[axis[g]] = at;
      upper.lo[axis[g]] = at;
      next.push_back(lower);
      next.push_back(upper);
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (group_of[i] < 0) continue;
      const std::size_t g = static_cast<std::size_t>(group_of[i]);
      group_of[i] = static_cast<int>(2 * g + (points[i][axis[g]] < high[g] ? 0 : 1));
    }
    level = std::move(next);
  }
  return part;
}

}  // namespace firn::detail
