// find_root (app/root_finder.hpp): Brent's method over a callback, as `firn calibrate` uses it.
#include "root_finder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <vector>

using firn::app::find_root;
using firn::app::RootOptions;
using firn::app::RootResult;
using firn::app::RootStop;
using firn::app::RootValue;

namespace {

/// An evaluator of an exact function, counting the points it is asked for.
firn::app::RootEvaluator exact(std::function<double(double)> f, int& calls) {
  return [f, &calls](const std::vector<double>& xs) {
    std::vector<RootValue> values;
    for (const double x : xs) values.push_back({f(x), 0.0}), ++calls;
    return values;
  };
}

RootOptions x_tolerance(double tol) {
  RootOptions options;
  options.x_tolerance = tol;
  return options;
}

}  // namespace

TEST_CASE("Brent's method converges on analytic functions to the x tolerance", "[root]") {
  struct Case {
    const char* name;
    std::function<double(double)> f;
    double lo, hi, root;
    int most_calls;  // Brent's bound is far above; these are what a superlinear method needs
  };
  const double cbrt2 = std::cbrt(2.0);
  const std::vector<Case> cases{
      {"x^3 - 2 (monotone cubic)", [](double x) { return x * x * x - 2; }, 0, 4, cbrt2, 14},
      {"x^3 + x - 1.5", [](double x) { return x * x * x + x - 1.5; }, -1, 3, 0.8612240997395736, 14},
      {"exp(x) - 5 (decreasing side first)", [](double x) { return 5 - std::exp(x); }, 0, 3, std::log(5.0), 14},
      {"cos(x) - x", [](double x) { return std::cos(x) - x; }, 0, 1, 0.7390851332151607, 12},
      {"a line", [](double x) { return 3 * x - 1; }, -10, 10, 1.0 / 3, 5},
      {"(x - 1)^5: flat at the root", [](double x) { return std::pow(x - 1, 5); }, 0, 3, 1.0, 120},
  };
  for (const auto& c : cases) {
    SECTION(c.name) {
      int calls = 0;
      const RootResult r = find_root(c.lo, c.hi, exact(c.f, calls), x_tolerance(1e-10));
      CAPTURE(r.best.x, calls);
      CHECK(firn::app::root_found(r.stop));
      CHECK(std::abs(r.best.x - c.root) <= 1e-9);
      // The bracket holds the root and the reported uncertainty covers the remaining distance.
      CHECK(std::min(r.best.x, r.other.x) <= c.root + 1e-12);
      CHECK(std::max(r.best.x, r.other.x) >= c.root - 1e-12);
      CHECK(calls == static_cast<int>(r.samples.size()));
      CHECK(calls <= c.most_calls);
    }
  }
}

TEST_CASE("Brent's method is faster than bisection on a smooth function", "[root]") {
  int calls = 0;
  const auto r = find_root(0, 4, exact([](double x) { return x * x * x - 2; }, calls), x_tolerance(1e-12));
  REQUIRE(firn::app::root_found(r.stop));
  // Bisection needs log2(4 / 1e-12) = 42 halvings.
  CHECK(calls < 20);
}

TEST_CASE("the f tolerance stops early, and the uncertainty covers the distance to the root", "[root]") {
  int calls = 0;
  RootOptions options;
  options.f_tolerance = 1e-3;
  const auto f = [](double x) { return x * x * x + x - 1.5; };
  const auto r = find_root(-1, 3, exact(f, calls), options);
  REQUIRE(r.stop == RootStop::tolerance);
  CHECK(std::abs(r.best.f) <= 1e-3);
  CHECK(r.x_sigma == 0.0);
  const double root = 0.8612240997395736;
  CHECK(std::abs(r.best.x - root) <= r.uncertainty * 1.05);
  CHECK(r.uncertainty > 0);
  CHECK(r.uncertainty < 1e-3);
  // The slope near the root is 3 x^2 + 1 = 3.23.
  CHECK(r.slope == Approx(3.23).epsilon(0.2));
}

TEST_CASE("an end on the target is the root", "[root]") {
  int calls = 0;
  const auto r = find_root(1, 5, exact([](double x) { return x - 1; }, calls), x_tolerance(1e-9));
  CHECK(r.stop == RootStop::tolerance);
  CHECK(r.best.x == 1.0);
  CHECK(calls == 2);
}

TEST_CASE("a target out of reach of the range is not bracketed", "[root]") {
  int calls = 0;
  const auto r = find_root(0, 1, exact([](double x) { return x * x + 1; }, calls), x_tolerance(1e-9));
  CHECK(r.stop == RootStop::not_bracketed);
  CHECK(calls == 2);
  CHECK(!firn::app::root_found(r.stop));
  CHECK(r.best.x == 0.0);  // the nearer end
  CHECK(r.other.x == 1.0);
}

TEST_CASE("points that contradict a monotone f stop the search", "[root]") {
  // Rises from 0 to 1 with a bump of 2 in the middle, where the first secant step lands.
  int calls = 0;
  const auto f = [](double x) { return x + 2 * std::exp(-std::pow((x - 0.5) / 0.1, 2)) - 0.5; };
  const auto r = find_root(0, 1, exact(f, calls), x_tolerance(1e-9));
  REQUIRE(r.stop == RootStop::not_monotone);
  CHECK(calls == 3);
  CHECK(r.violation_left.x == Approx(0.5).margin(0.01));
  CHECK(r.violation_right.x == 1.0);
  CHECK(r.violation_left.f > r.violation_right.f);
}

TEST_CASE("a dip smaller than the scatter is not a contradiction", "[root]") {
  // f(0.5) lies 0.05 above f(1) with standard errors of 0.1: within the scatter.
  std::vector<std::vector<double>> asked;
  const firn::app::RootEvaluator f = [&](const std::vector<double>& xs) {
    asked.push_back(xs);
    std::vector<RootValue> values;
    for (const double x : xs) values.push_back({x == 0.5 ? 0.55 : x - 0.5, 0.1});
    return values;
  };
  RootOptions options;
  options.x_tolerance = 1e-6;
  const auto r = find_root(0, 1, f, options);
  CHECK(r.stop != RootStop::not_monotone);
}

TEST_CASE("with noise the search stops when the target is inside the scatter", "[root]") {
  // Each point is the mean of 8 "seeds" of x^3 + x + 0.3 n_k; the n_k are fixed per seed (common
  // random numbers), so f is deterministic; its standard error is 0.3 sd(n) / sqrt(8).
  const std::vector<double> offsets{0.9, -1.3, 0.4, 1.7, -0.6, -0.2, 1.1, -1.5};
  double mean_offset = 0;
  for (const double o : offsets) mean_offset += o / offsets.size();
  double var = 0;
  for (const double o : offsets) var += (o - mean_offset) * (o - mean_offset) / (offsets.size() - 1);
  const double se = 0.3 * std::sqrt(var / offsets.size());
  int calls = 0;
  const firn::app::RootEvaluator f = [&](const std::vector<double>& xs) {
    std::vector<RootValue> values;
    for (const double x : xs) {
      ++calls;
      values.push_back({x * x * x + x + 0.3 * mean_offset - 1.0, se});
    }
    return values;
  };
  RootOptions options;
  options.x_tolerance = 1e-12;
  const auto r = find_root(-3, 5, f, options);
  CAPTURE(r.best.x, r.best.f, r.x_sigma, r.uncertainty, calls);
  REQUIRE((r.stop == RootStop::scatter || r.stop == RootStop::bracket_scatter));
  CHECK(std::abs(r.best.f) <= se);
  CHECK(calls < 15);  // fewer than the x tolerance alone would need
  // The scatter carried to x through the local slope, 3 x^2 + 1 = 2.40 at the root.
  const double root = 0.6823278038280193;  // of the noiseless x^3 + x - 1
  CHECK(r.x_sigma == Approx(se / (3 * root * root + 1)).epsilon(0.3));
  CHECK(std::abs(r.best.x - root) <= r.uncertainty);
}

TEST_CASE("the search gives up after max_evaluations points", "[root]") {
  int calls = 0;
  RootOptions options;
  options.x_tolerance = 0;
  options.max_evaluations = 6;
  const auto r = find_root(0, 1, exact([](double x) { return std::pow(x - 0.3, 9); }, calls), options);
  CHECK(r.stop == RootStop::max_evaluations);
  CHECK(calls == 6);
}

TEST_CASE("an evaluator's exception leaves find_root", "[root]") {
  int calls = 0;
  const firn::app::RootEvaluator f = [&](const std::vector<double>& xs) -> std::vector<RootValue> {
    if (++calls == 2) throw std::runtime_error("run failed");
    std::vector<RootValue> values;
    for (const double x : xs) values.push_back({x - 0.3, 0});
    return values;
  };
  CHECK_THROWS_WITH(find_root(0, 1, f, x_tolerance(1e-9)), "run failed");
}
