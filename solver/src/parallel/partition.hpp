#pragma once
// Recursive coordinate bisection of space over the ranks: each cut halves a group of ranks along
// the longest side of its particles' box, where the work on either side is in proportion to the
// ranks on that side. Every rank computes the same cuts (from sums over all ranks), so every rank
// knows every rank's box.
#include <firn/communicator.hpp>
#include <firn/domain.hpp>
#include <firn/types.hpp>

#include <vector>

namespace firn::detail {

struct Partition {
  struct Cut {
    int axis = 0;
    double at = 0.0;     ///< x[axis] < at goes below
    int below = -1, above = -1;  ///< child nodes, or -1
    int rank = -1;       ///< a leaf's rank
  };
  std::vector<Cut> nodes;  ///< nodes[0] is the root
  std::vector<Vec3> lo, hi;  ///< each rank's box (infinite at the outer faces)

  /// The rank whose box holds x.
  int owner(const Vec3& x) const;
  /// The squared distance from x to rank q's box (0 inside it); across a periodic axis of
  /// `periodic` (nullptr: none) to the nearest image of x.
  double distance2(int q, const Vec3& x, const PeriodicBox* periodic = nullptr) const;
};

/// Cuts space over comm's ranks for the points (this rank's share) with their weights.
Partition bisect(Communicator& comm, const std::vector<Vec3>& points, const std::vector<double>& weights);

}  // namespace firn::detail
