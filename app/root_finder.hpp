#pragma once
// Brent's method (R. P. Brent, "Algorithms for Minimization without Derivatives", 1973, ch. 4)
// for a root of a noisy, expensive function: each value comes with its standard error, the
// search stops when the remaining bracket is lost in that scatter, and the points it saw are
// checked for monotony. Pure: the function is a callback (`firn calibrate` runs scenes in it,
// tests/test_root_finder.cpp analytic functions).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace firn::app {

/// f(x) = result - target at one x, with the standard error of the result (0: exact).
struct RootValue {
  double f = 0.0;
  double sigma = 0.0;
};

struct RootSample {
  double x = 0.0;
  double f = 0.0;
  double sigma = 0.0;
};

struct RootOptions {
  double f_tolerance = 0.0;  ///< stop when |f(best)| <= this
  double x_tolerance = 0.0;  ///< stop when the bracket is narrower than this (plus rounding)
  int max_evaluations = 100;  ///< points, the two ends included
};

enum class RootStop {
  tolerance,        ///< |f(best)| <= f_tolerance (or f(best) == 0)
  scatter,          ///< |f(best)| <= its standard error: the target is within the scatter
  bracket_scatter,  ///< the values at the bracket's ends differ by less than their standard errors together
  bracket_width,    ///< the bracket is narrower than x_tolerance
  not_bracketed,    ///< f(lo) and f(hi) have the same sign
  not_monotone,     ///< two neighbouring points go against the direction of f(lo) -> f(hi)
  max_evaluations,  ///< max_evaluations points and no stop
};

/// Whether the search found a root (the first four stops).
inline bool root_found(RootStop stop) {
  return stop == RootStop::tolerance || stop == RootStop::scatter || stop == RootStop::bracket_scatter ||
         stop == RootStop::bracket_width;
}

struct RootResult {
  RootStop stop = RootStop::max_evaluations;
  RootSample best;                  ///< the evaluated point with the smallest |f| of the final bracket
  RootSample other;                 ///< the bracket's other end (f of the other sign)
  std::vector<RootSample> samples;  ///< every evaluated point, in order
  double slope = 0.0;               ///< df/dx near best (see local_slope)
  double x_sigma = 0.0;             ///< best.sigma / |slope|: the seed scatter carried to x
  double x_search = 0.0;            ///< |best.f| / |slope|: how far the root still is from best
  double uncertainty = 0.0;         ///< x_search + x_sigma: the search's offset (of known sign) plus the scatter
  RootSample violation_left, violation_right;  ///< for not_monotone: the offending neighbours, by x
};

/// The evaluator: f at each x given (two at once for the ends, then one at a time). It may throw;
/// the exception leaves find_root.
using RootEvaluator = std::function<std::vector<RootValue>(const std::vector<double>& xs)>;

namespace root_detail {

/// The least-squares slope of the samples within |bracket| of best (at least best and the other
/// end); the secant across the bracket when that slope has the wrong sign or too few points.
inline double local_slope(const std::vector<RootSample>& samples, const RootSample& best, const RootSample& other) {
  const double secant = other.x != best.x ? (other.f - best.f) / (other.x - best.x) : 0.0;
  const double window = std::abs(other.x - best.x);
  double sx = 0, sf = 0, n = 0;
  for (const auto& s : samples)
    if (std::abs(s.x - best.x) <= window * (1 + 1e-12)) sx += s.x, sf += s.f, n += 1;
  if (n < 2) return secant;
  const double mx = sx / n, mf = sf / n;
  double sxx = 0, sxf = 0;
  for (const auto& s : samples)
    if (std::abs(s.x - best.x) <= window * (1 + 1e-12)) sxx += (s.x - mx) * (s.x - mx), sxf += (s.x - mx) * (s.f - mf);
  if (sxx <= 0) return secant;
  const double fit = sxf / sxx;
  return fit * secant > 0 ? fit : secant;
}

/// The first pair of neighbours (sorted by x) whose values go against `direction` (+1: f grows
/// from lo to hi) by more than their standard errors together.
inline bool find_violation(std::vector<RootSample> samples, double direction, RootSample& left, RootSample& right) {
  std::sort(samples.begin(), samples.end(), [](const RootSample& a, const RootSample& b) { return a.x < b.x; });
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const auto& a = samples[k - 1];
    const auto& b = samples[k];
    if ((b.f - a.f) * direction < -(a.sigma + b.sigma)) {
      left = a, right = b;
      return true;
    }
  }
  return false;
}

}  // namespace root_detail

/// A root of f in [lo, hi] by Brent's method (inverse quadratic and secant steps, bisection when
/// they do not shrink the bracket fast enough). Stops, checked after each point in this order:
/// tolerance, scatter, bracket_scatter, bracket_width; not_monotone as soon as the points seen
/// contradict a monotone f; max_evaluations. lo < hi.
inline RootResult find_root(double lo, double hi, const RootEvaluator& evaluate, const RootOptions& options) {
  RootResult result;
  auto finish = [&](RootStop stop, const RootSample& best, const RootSample& other) {
    result.stop = stop;
    result.best = best;
    result.other = other;
    if (root_found(stop)) {
      result.slope = root_detail::local_slope(result.samples, best, other);
      if (result.slope != 0 && std::isfinite(result.slope)) {
        result.x_sigma = best.sigma / std::abs(result.slope);
        result.x_search = std::abs(best.f) / std::abs(result.slope);
      } else {
        result.x_sigma = result.x_search = std::abs(other.x - best.x);
      }
      result.uncertainty = result.x_search + result.x_sigma;
    }
    return result;
  };

  const auto ends = evaluate({lo, hi});
  RootSample a{lo, ends.at(0).f, ends.at(0).sigma};
  RootSample b{hi, ends.at(1).f, ends.at(1).sigma};
  result.samples = {a, b};
  const double direction = b.f >= a.f ? 1.0 : -1.0;
  // An end already on the target.
  const RootSample& nearer = std::abs(a.f) <= std::abs(b.f) ? a : b;
  const RootSample& farther = std::abs(a.f) <= std::abs(b.f) ? b : a;
  if (std::abs(nearer.f) <= options.f_tolerance || nearer.f == 0.0) return finish(RootStop::tolerance, nearer, farther);
  if ((a.f > 0) == (b.f > 0)) {
    if (std::abs(nearer.f) <= nearer.sigma) return finish(RootStop::scatter, nearer, farther);
    return finish(RootStop::not_bracketed, nearer, farther);
  }

  constexpr double eps = std::numeric_limits<double>::epsilon();
  RootSample c = b;  // c: the bracket's other end; b: the best point; a: the previous b
  double d = 0.0, e = 0.0;
  while (true) {
    if ((b.f > 0) == (c.f > 0)) {
      c = a;
      d = e = b.x - a.x;
    }
    if (std::abs(c.f) < std::abs(b.f)) {
      a = b;
      b = c;
      c = a;
    }
    const double tol = 2 * eps * std::abs(b.x) + 0.5 * options.x_tolerance;
    const double m = 0.5 * (c.x - b.x);
    if (std::abs(b.f) <= options.f_tolerance || b.f == 0.0) return finish(RootStop::tolerance, b, c);
    if (std::abs(b.f) <= b.sigma) return finish(RootStop::scatter, b, c);
    if (std::abs(b.f - c.f) <= b.sigma + c.sigma) return finish(RootStop::bracket_scatter, b, c);
    if (std::abs(m) <= tol) return finish(RootStop::bracket_width, b, c);
    if (static_cast<int>(result.samples.size()) >= options.max_evaluations)
      return finish(RootStop::max_evaluations, b, c);

    if (std::abs(e) >= tol && std::abs(a.f) > std::abs(b.f)) {
      // Interpolate: secant through a and b, or inverse quadratic through a, b and c.
      double p, q;
      const double s = b.f / a.f;
      if (a.x == c.x) {
        p = 2 * m * s;
        q = 1 - s;
      } else {
        const double qa = a.f / c.f, r = b.f / c.f;
        p = s * (2 * m * qa * (qa - r) - (b.x - a.x) * (r - 1));
        q = (qa - 1) * (r - 1) * (s - 1);
      }
      if (p > 0) q = -q;
      else p = -p;
      if (2 * p < std::min(3 * m * q - std::abs(tol * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = e = m;  // bisection
      }
    } else {
      d = e = m;
    }
    a = b;
    const double x = b.x + (std::abs(d) > tol ? d : (m > 0 ? tol : -tol));
    const auto value = evaluate({x}).at(0);
    b = RootSample{x, value.f, value.sigma};
    result.samples.push_back(b);
    if (root_detail::find_violation(result.samples, direction, result.violation_left, result.violation_right))
      return finish(RootStop::not_monotone, b, c);
  }
}

}  // namespace firn::app
