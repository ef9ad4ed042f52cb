#pragma once
// `firn calibrate`: the value of one scene parameter at which a result the scene reports reaches
// a target, by Brent's method (root_finder.hpp) over child `firn run` processes
// (child_runs.hpp), each point the mean of --seeds runs (docs/calibrate.md).
#include <filesystem>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace firn::app {

/// Bad usage of `firn calibrate` (exit status 2).
class CalibrateUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// --target RESULT=VALUE[UNIT]
struct CalibrateTarget {
  std::string result;
  double value = 0.0;
  std::string unit;  ///< empty: none given, any unit the scene prints
  std::string text;  ///< the value and unit as given
};

/// Parses RESULT=VALUE[UNIT] ("compressive_strength=1.5kPa", "x=2", "density=350 kg/m3").
CalibrateTarget parse_calibrate_target(const std::string& text);
/// Parses LO,HI (two finite numbers, LO < HI).
std::pair<double, double> parse_calibrate_range(const std::string& text);
/// Whether a unit given in --target names the unit the scene printed: the same spelling, or the
/// same but for '^' (kg/m^3 and kg/m3).
bool same_unit(const std::string& given, const std::string& printed);

struct CalibrateOptions {
  std::filesystem::path scene;
  std::string param;
  CalibrateTarget target;
  double lo = 0.0, hi = 0.0;
  int seeds = 0;  ///< 0: the scene's own seed, no --set of it; K: seed = 1..K at each point
  std::string seed_param = "seed";
  std::vector<std::pair<std::string, std::string>> sets;  ///< fixed --set KEY=VALUE for every run
  double tolerance = -1;  ///< on the result, in its unit; < 0: 1e-3 x |target|
  int max_points = 30;
  std::filesystem::path out_dir;  ///< empty: default_calibrate_dir(scene)
  int jobs = 1;
  int threads = 0;  ///< per run; 0: default_threads_per_run(jobs)
  bool plot = true;
  std::string command_line;
};

/// out/calibrate_<scene stem>
std::filesystem::path default_calibrate_dir(const std::filesystem::path& scene);

/// Runs the calibration. Returns the exit status: 0 found, 1 a run failed, no root in the range
/// or no convergence, 2 bad usage found on the way (an unknown parameter or result, a unit that
/// is not the result's).
int run_calibrate(const CalibrateOptions& options, std::ostream& out);

}  // namespace firn::app
