#pragma once
// Tests' statistics of sphere sizes: the Kolmogorov-Smirnov statistic of diameters against a cut
// lognormal (test_insertion.cpp, test_packing.cpp).
#include <firn/sizes.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace firn_test {

/// The largest gap between the sample's distribution function (diameters, any order) and the cut
/// lognormal's; below 1.63 / sqrt(n) the sample passes at 1 %.
inline double lognormal_ks_statistic(std::vector<double> d, const firn::SizeDistribution& sizes) {
  std::sort(d.begin(), d.end());
  const auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  const auto z = [&](double x) { return (std::log(x) - std::log(sizes.median)) / sizes.sigma; };
  const double lo = phi(z(sizes.min)), hi = phi(z(sizes.max));
  double ks = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double cdf = (phi(z(d[k])) - lo) / (hi - lo);
    ks = std::max({ks, std::abs(cdf - static_cast<double>(k) / static_cast<double>(d.size())),
                   std::abs(cdf - static_cast<double>(k + 1) / static_cast<double>(d.size()))});
  }
  return ks;
}

}  // namespace firn_test
