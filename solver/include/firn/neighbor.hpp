#pragma once
// Neighbour search: a cell grid builds a Verlet list of pairs within
// (Ri + Rj + skin); the list is rebuilt only when some particle has moved more
// than half the skin since the last build. Spheres of sizes 1:2 and more apart go into a grid
// per size level, so a small sphere's search does not grow with the largest sphere. Works in an unbounded domain: the grid's
// cells are hashed into about two buckets a particle, so its cost follows the particle
// count, not how far apart the particles are. On periodic axes the cells wrap around and the
// pairs are found between nearest images.
#include <firn/domain.hpp>
#include <firn/particles.hpp>

#include <cstdint>
#include <vector>

namespace firn {

class NeighborList {
 public:
  /// Pairs (first[k] < second[k]) sorted by first, then second.
  std::vector<Index> first, second;

  double skin = 0.0;
  int threads = 0;  ///< OpenMP threads for the build; 0: the default
  /// The periodic axes: pairs are found across them, between nearest images. Each must be at
  /// least 3 x (2 rmax + skin) long, else build() throws Error naming the axis.
  PeriodicBox periodic;

  /// True when a particle has moved more than skin/2 since the last build
  /// (or the particle count changed).
  bool needs_rebuild(const ParticleStore& p) const;
  /// The two halves of needs_rebuild, for a caller that checks the particles inside a loop
  /// of its own (the integrator's drift): whether the list was built for these particles at
  /// all, and whether particle i at x has moved more than skin/2 from where the list saw it
  /// (true for a non-finite x).
  bool built_for(const ParticleStore& p) const { return builds_ > 0 && p.size() == built_at_.size(); }
  bool moved_too_far(std::size_t i, const Vec3& x) const {
    return !((x - built_at_[i]).squaredNorm() <= rebuild_reach2());
  }
  /// The square of how far a particle may move from built_at() before the list is rebuilt.
  double rebuild_reach2() const { return 0.25 * skin * skin; }
  void build(const ParticleStore& p);

  std::size_t builds() const { return builds_; }

  /// Brute-force reference used by the tests (nearest images on `periodic`'s axes).
  static std::vector<std::pair<Index, Index>> brute_force(const ParticleStore& p, double skin,
                                                          const PeriodicBox& periodic = {});

  /// An order of the particles that keeps neighbours close in memory and cuts well between
  /// threads: slabs `slab` thick (the list's cell) across the longest side of the particles'
  /// bounding box, in turn along it, each slab's particles in recursive-bisection order (halved at
  /// the median of the longest side down to 16, a k-d tree's leaves in turn). Threads own
  /// contiguous ranges of particles, so each meets the next at a plane across the longest side
  /// (its smallest face), and the particles on both sides of it, whose data cross between the
  /// cores every step, are a few contiguous slabs instead of scattered cache lines.
  static std::vector<Index> locality_order(const ParticleStore& p, double slab);
  /// Positions at the last build (the rebuild trigger's reference), for checkpoints.
  const std::vector<Vec3>& built_at() const { return built_at_; }
  /// Puts back a list saved by a checkpoint (pairs, reference positions, build count).
  void restore(std::vector<Index> first_of_pairs, std::vector<Index> second_of_pairs, std::vector<Vec3> built_at,
               std::size_t builds);

 private:
  /// build() for sizes at least 1:2 apart: a grid per size level (neighbor.cpp).
  void build_by_size(const ParticleStore& p, double rmin, double rmax);

  std::vector<Vec3> built_at_;
  std::size_t builds_ = 0;
  std::vector<Index> cell_start_, cell_particles_;
};

/// What one list build costs, in tests of listed pairs per particle (the pair loop's test of a
/// pair that does not touch): a build with its history carry-over against a listed pair's test,
/// both measured on the granular benchmark (docs/benchmarks.md, "The skin's cost model").
inline constexpr double rebuild_cost_in_pair_tests = 100.0;

/// The skin that makes a step cheapest for particles whose fastest moves `travel_per_step` (m)
/// relative to the list, given that a list of skin `skin` holds `idle_pairs` pairs that do not
/// touch. Each step tests every listed pair, and the list lasts (skin / 2) / travel_per_step steps,
/// after which a build costs rebuild_cost_in_pair_tests tests per particle. With the idle pairs
/// in proportion to the skin, the sum of the two per step is least where they are equal:
/// s* = sqrt(2 K N u s / idle). A model of counts, not of timings, so that every machine and
/// thread count chooses the same skins and gets the same results. Infinite without idle pairs.
double balanced_skin(double skin, std::size_t particles, std::size_t idle_pairs, double travel_per_step);

}  // namespace firn
