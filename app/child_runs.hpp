#pragma once
// What `firn sweep` and `firn calibrate` share: child `firn run` processes started a few at a
// time (fork, exec of /proc/self/exe, waitpid), what each printed read back from its log.txt,
// and the table of runs written as CSV and Markdown (docs/sweep.md, docs/calibrate.md).
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <sys/types.h>
#include <vector>

namespace firn::app {

/// One result of a run: from its record (run.json) in the shortest form that reads back the
/// same double (inf, nan), or a `result NAME = VALUE UNIT` line as printed.
struct RunResult {
  std::string name;  ///< with _2, _3, ... when a run reports the same name again
  std::string value;
  std::string unit;
};

/// One child process `firn ARGS...`. A `firn run` writes its own record and log (run.json,
/// log.txt) in its folder and is started with --overwrite; what it prints goes to a console
/// file beside the folder, kept as run_NNN.console.txt only when it wrote no record. A
/// `firn check` prints into DIR/log.txt.
struct ChildRun {
  int number = 0;                 ///< 1-based; its folder is run_dir_name(number, ...)
  std::vector<std::string> args;  ///< after the executable: run SCENE --set ... --out DIR --threads T
  std::filesystem::path dir;
  pid_t pid = -1;
  std::chrono::steady_clock::time_point started;
  bool finished = false;
  double wall_s = 0.0;
  int exit_status = 0;  ///< 128 + N when killed by signal N, as a shell reports it
  std::string error;    ///< the first line of the error of a failed run
  std::vector<RunResult> results;
  std::optional<double> particle_steps_per_s;  ///< over all its sim:run calls
  std::optional<double> timestep_fraction;     ///< the largest of its simulations
  std::vector<std::string> check_results;      ///< `firn check`: the names after "check: results it reports:"
  std::filesystem::path console;               ///< what a run printed, when it left no record
};

/// `result NAME = VALUE UNIT   (paper: TEXT)`
std::optional<RunResult> parse_result_line(const std::string& line);

/// A `firn run`'s results, rates, time step and (failed) error from its record, run.dir/run.json
/// (or from what it printed when it wrote none); a `firn check`'s from run.dir/log.txt.
void read_run_log(ChildRun& run);
/// Where to read what a run printed: its log.txt, or the kept console file.
std::filesystem::path run_log_of(const ChildRun& run);

/// run_001 ... (at least three digits, more when `runs` needs them)
std::string run_dir_name(int number, int runs);

/// Starts the runs, at most `jobs` at once, each in its folder (created); calls on_finished on
/// each as it ends (its log read, wall_s and exit_status set), in the order they end. A run that
/// cannot be started ends at once with exit status 127 and an error that starts with `who`.
void run_children(const std::vector<ChildRun*>& runs, int jobs, const std::string& who,
                  const std::function<void(ChildRun&)>& on_finished);

/// A table of runs: some leading columns, then a column NAME_UNIT per result the runs reported
/// (in the order they first appear), then wall_time_s, particle_steps_per_s, timestep_fraction,
/// exit_status, error. Only finished runs get a row.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
Table runs_table(const std::vector<std::string>& lead_header, const std::vector<const ChildRun*>& runs,
                 const std::function<std::vector<std::string>(const ChildRun&)>& lead_cells);

std::string table_csv(const Table& table);
/// The Markdown table (header, alignment row, rows); numbers right-aligned, `error` left.
std::string table_markdown(const Table& table);

/// "name = value unit, ..." of a run's results (a dimensionless "-" unit left out).
std::string describe_results(const ChildRun& run);

/// " done in W s: name = value unit, ..." of a run that passed, " failed (exit status N) in
/// W s: ERROR" of one that did not: the line sweep and calibrate print as each run ends.
std::string describe_outcome(const ChildRun& run);

/// printf of one double.
std::string format_number(const char* spec, double x);

/// The cores this process may use, divided by `jobs`, at least 1.
int default_threads_per_run(int jobs);

/// argv as a shell command line (quoted where needed), argv[0] shown as "firn".
std::string shell_command_line(int argc, char** argv);

}  // namespace firn::app
