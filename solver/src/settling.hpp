#pragma once
// Solver-internal: the settled packing's minimisation (settling.cpp), used by packing.cpp.
#include <firn/packing.hpp>
#include <firn/sizes.hpp>

#include <cstdint>
#include <vector>

namespace firn::detail {

/// Fills a box or cylinder region with spheres settled under their weight (see
/// settle_spheres in packing.hpp) and returns the centres wholly inside it, lowest first.
/// The region and diameter are checked by the caller.
/// On `periodic`'s axes (a box region spanning them) there are no walls: the spheres meet across the
/// faces, and every centre inside the period is kept.
std::vector<Vec3> settle_in(const PackingRegion& region, double diameter, std::uint64_t seed,
                            const PeriodicBox& periodic = {});

/// Spheres of several sizes, settled: centres and radii (m), lowest first.
struct Settled {
  std::vector<Vec3> centres;
  std::vector<double> radii;
};

/// settle_in for spheres whose diameters are drawn from `sizes` (seeded, each before its place):
/// lengths in diameters of the largest, each sphere's weight in proportion to its volume, the
/// pairs touching at the sum of their radii. The distribution is checked by the caller.
Settled settle_sized_in(const PackingRegion& region, const SizeDistribution& sizes, std::uint64_t seed,
                        const PeriodicBox& periodic = {});

/// The spheres' centres sit this fraction of a diameter apart at least (minimised as spheres
/// of (1 + shell_gap) diameters): the settled spheres do not overlap.
inline constexpr double shell_gap = 2e-3;

}  // namespace firn::detail
