#pragma once
// Built-in insertion (Simulation::add_insertion): spheres added in a region as the run goes, at a
// rate, never overlapping what is there, as LIGGGHTS's insert/rate/region does. The solver places
// them between steps at the insertion's events, so that the production and the reference step,
// and a resumed run, insert the same spheres at the same steps.
#include <firn/packing.hpp>
#include <firn/sizes.hpp>
#include <firn/types.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace firn {

struct Insertion {
  std::string name;
  PackingRegion region;          ///< every sphere's centre is placed so that the sphere lies inside it
  double rate = 0.0;             ///< spheres per second
  double diameter = 0.0;         ///< m: one size (sizes.kind single); or give `sizes`
  SizeDistribution sizes;        ///< used when its kind is not single
  double density = 917.0;        ///< of the spheres' material, kg/m^3
  Index material = 0;
  Vec3 velocity = Vec3::Zero();  ///< of every inserted sphere, m/s
  std::uint64_t seed = 1;
  double start = 0.0;            ///< s: the first event
  double until_time = std::numeric_limits<double>::infinity();  ///< s: no event after
  std::size_t until_count = std::numeric_limits<std::size_t>::max();  ///< spheres in all
  double every = 0.0;            ///< s between events; 0: a sphere's diameter at the insertion speed (Engine)
  /// Spheres placed per event at most, as a share of what the region holds at this solid fraction:
  /// a region too small for the rate is refused rather than filled solid.
  static constexpr double most_solid_fraction = 0.3;

  // What the solver keeps (and checkpoints).
  std::size_t inserted = 0;      ///< spheres inserted so far
  std::int64_t events = 0;       ///< events so far
  std::size_t behind = 0;        ///< spheres due but not yet placed (no room at the last event)

  /// Throws Error naming the field: a positive rate and diameter (or valid sizes), a valid region.
  void validate() const;
  /// The sizes in use: `sizes`, or the single `diameter`.
  SizeDistribution distribution() const;
  /// Spheres due once the event at time t is done: each event places the spheres of the interval it
  /// starts (the rate's whole spheres from `start` to t + every, or to until_time), at most until_count.
  std::size_t due_by(double t) const;
  /// Whether an event at time t has nothing to do: the count is reached, or t is at or after until_time.
  bool finished(double t) const { return inserted >= until_count || t >= until_time; }
};

}  // namespace firn
