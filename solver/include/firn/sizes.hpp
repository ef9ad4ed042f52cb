#pragma once
// Sphere size distributions (sim:pack and sim:insert): one diameter, mass fractions of listed
// diameters, or a lognormal cut to a range. Real snow grains are 0.2-2 mm; the paper's spheres
// are one size.
#include <firn/types.hpp>

#include <cmath>
#include <utility>
#include <vector>

namespace firn {

/// The sizes of spheres (packed or inserted): one diameter, a list of {diameter, mass fraction}, or a lognormal
/// of the diameter by number (median, spread sigma of ln D) cut to [min, max].
struct SizeDistribution {
  enum class Kind { single, fractions, lognormal } kind = Kind::single;
  double diameter = 0.0;                              ///< single
  std::vector<std::pair<double, double>> fractions;   ///< {diameter m, mass fraction}, adding up to 1
  double median = 0.0, sigma = 0.0, min = 0.0, max = 0.0;  ///< lognormal, m (sigma: of ln D)

  /// Throws Error naming what is wrong (fractions that do not add up to 1 within 1e-6, ...).
  void validate() const;
  double smallest() const;
  double largest() const;
  /// The mean sphere volume by number, m^3 (for a mass rate and the room check).
  double mean_volume() const;
  /// A diameter drawn with `uniform()` (numbers in [0, 1)): by number share for the fractions, and
  /// for the lognormal a normal of ln D (Box-Muller) drawn again until inside [min, max].
  template <class Uniform>
  double draw(Uniform&& uniform) const {
    if (kind == Kind::single) return diameter;
    if (kind == Kind::fractions) {
      double total = 0.0;  // the share of diameter i by number: (f_i / d_i^3) / sum_j (f_j / d_j^3)
      for (const auto& [d, f] : fractions) total += f / (d * d * d);
      double at = uniform() * total;
      for (const auto& [d, f] : fractions) {
        at -= f / (d * d * d);
        if (at < 0.0) return d;
      }
      return largest();
    }
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const double u1 = uniform(), u2 = uniform();
      const double g = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
      const double d = median * std::exp(sigma * g);
      if (d >= min && d <= max) return d;
    }
    return median;
  }
};

}  // namespace firn
