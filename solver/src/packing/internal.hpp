#pragma once
// What the packing files share: the numbers in their messages (6 significant digits,
// densities 4) and the check of a deposition's region and diameter.
#include <firn/packing.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace firn::detail {

inline std::string number_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}

inline std::string density_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", x);
  return buffer;
}

inline std::string vec_text(const Vec3& v) {
  std::string text(1, '[');  // appending, not "[" + ...: GCC 12 warns falsely (-Wrestrict) on that
  text += number_text(v.x());
  text += ", ";
  text += number_text(v.y());
  text += ", ";
  text += number_text(v.z());
  text += ']';
  return text;
}

/// The region and diameter deposit_spheres accepts; throws Error otherwise (deposition.cpp).
void check_deposition(const PackingRegion& region, double diameter);

/// Spheres of several sizes settled into the region (a mesh region: its box, cut to the spheres
/// wholly inside the surface, keeping the largest touching group): centres and radii, lowest
/// first (deposition.cpp). Checks the region against the largest and the count against the smallest.
struct SizedSpheres {
  std::vector<Vec3> centres;
  std::vector<double> radii;
};
SizedSpheres settle_sized_spheres(const PackingRegion& region, const SizeDistribution& sizes, std::uint64_t seed,
                                  const PeriodicBox& periodic);

}  // namespace firn::detail
