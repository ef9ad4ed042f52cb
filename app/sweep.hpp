#pragma once
// `firn sweep`: runs a scene over the grid (Cartesian product) of --set values, each
// run a child process `firn run SCENE --set k=v ... --out DIR/run_NNN --threads T`,
// and tabulates what each run printed in DIR/sweep.csv and DIR/sweep.md (docs/sweep.md).
#include "child_runs.hpp"

#include <filesystem>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace firn::app {

/// One --set KEY=V1,V2,...: a swept parameter (several values) or a fixed override (one).
struct SweepParam {
  std::string key;
  std::vector<std::string> values;
  bool swept() const { return values.size() > 1; }
};

/// A malformed --set or a grid too large: bad usage (exit status 2).
class SweepUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The most runs one sweep may have.
constexpr long max_sweep_runs = 10000;

/// Parses the --set options of `firn sweep`. Throws SweepUsageError for a missing '=', an
/// empty key, an empty value list or value, a key given twice, or more than max_sweep_runs runs.
std::vector<SweepParam> parse_sweep_sets(const std::vector<std::string>& sets);

struct SweepOptions {
  std::filesystem::path scene;
  std::vector<SweepParam> params;  ///< in command-line order: the first varies slowest
  std::filesystem::path out_dir;   ///< empty: default_sweep_dir(scene)
  int jobs = 1;                    ///< runs at once
  int threads = 0;                 ///< OpenMP threads per run; 0: default_threads_per_run(jobs)
  std::string command_line;        ///< shown in sweep.md
};

/// out/sweep_<scene stem>
std::filesystem::path default_sweep_dir(const std::filesystem::path& scene);

/// Runs the sweep, printing a line per finished run to `out`. Returns the exit status:
/// 0 if every run passed, 1 if any failed or the table could not be written.
int run_sweep(const SweepOptions& options, std::ostream& out);

}  // namespace firn::app
