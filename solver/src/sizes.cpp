// Sphere size distributions (firn/sizes.hpp).
#include <firn/sizes.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace firn {

void SizeDistribution::validate() const {
  const auto positive = [](double x) { return x > 0 && std::isfinite(x); };
  switch (kind) {
    case Kind::single:
      if (!positive(diameter)) throw Error("diameter must be > 0 m");
      return;
    case Kind::fractions: {
      if (fractions.empty()) throw Error("sizes: no {diameter, mass fraction} given");
      double sum = 0.0;
      for (const auto& [d, f] : fractions) {
        if (!positive(d)) throw Error("sizes: a diameter must be > 0 m");
        if (!(f >= 0) || !std::isfinite(f)) throw Error("sizes: a mass fraction must be >= 0");
        sum += f;
      }
      if (std::abs(sum - 1.0) > 1e-6) {
        std::ostringstream o;
        o << "sizes: the mass fractions add up to " << sum << ", not 1";
        throw Error(o.str());
      }
      return;
    }
    case Kind::lognormal:
      if (!positive(median) || !(sigma >= 0) || !std::isfinite(sigma) || !positive(min) || !positive(max) ||
          !(min <= median && median <= max))
        throw Error("lognormal: needs median > 0, sigma >= 0 and 0 < min <= median <= max (m)");
      return;
  }
}

double SizeDistribution::smallest() const {
  if (kind == Kind::single) return diameter;
  if (kind == Kind::lognormal) return min;
  double d = std::numeric_limits<double>::infinity();
  for (const auto& [di, f] : fractions)
    if (f > 0) d = std::min(d, di);
  return d;
}

double SizeDistribution::largest() const {
  if (kind == Kind::single) return diameter;
  if (kind == Kind::lognormal) return max;
  double d = 0.0;
  for (const auto& [di, f] : fractions)
    if (f > 0) d = std::max(d, di);
  return d;
}

double SizeDistribution::mean_volume() const {
  const auto volume = [](double d) { return pi / 6.0 * d * d * d; };
  if (kind == Kind::single) return volume(diameter);
  if (kind == Kind::fractions) {
    // Mass fractions f_i of spheres of volume v_i: number shares f_i / v_i; the mean volume by number
    // is the total mass over the number, sum f_i / sum (f_i / v_i).
    double number = 0.0;
    for (const auto& [d, f] : fractions) number += f / volume(d);
    return 1.0 / number;
  }
  // The lognormal cut to [min, max], by quadrature over ln D.
  double weight = 0.0, sum = 0.0;
  const double lo = std::log(min), hi = std::log(max);
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const double x = lo + (hi - lo) * (k + 0.5) / n;
    const double p = sigma > 0 ? std::exp(-0.5 * std::pow((x - std::log(median)) / sigma, 2)) : (k == n / 2);
    weight += p;
    sum += p * volume(std::exp(x));
  }
  return sigma > 0 ? sum / weight : volume(median);
}

}  // namespace firn
