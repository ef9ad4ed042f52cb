#pragma once
// A run's record in its output folder (docs/output.md): run.json, what the run was (version,
// commit, build, command line, parameters, threads, host) and how it went (times, steps,
// results, exit status and reason), and log.txt, everything the run printed.
#include "scene/scene.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <streambuf>
#include <string>
#include <vector>

namespace firn::app {

/// Copies everything written to std::cout and std::cerr into a file, in the order it was
/// written, while it still goes to the terminal as before. Restores the streams when it ends.
class OutputLog {
 public:
  /// Opens `file` (appended to when `append`, else emptied); throws Error naming it.
  OutputLog(const std::filesystem::path& file, bool append);
  ~OutputLog();
  OutputLog(const OutputLog&) = delete;
  OutputLog& operator=(const OutputLog&) = delete;
  /// A stream into the log alone, in order with the rest: what --quiet keeps off the terminal.
  std::ostream& log_only() { return *log_only_; }

 private:
  class Sink;
  class Tee;
  std::unique_ptr<Sink> sink_;
  std::unique_ptr<Tee> out_, err_, log_only_buf_;
  std::unique_ptr<std::ostream> log_only_;
  std::streambuf *old_out_, *old_err_;
};

/// What `firn run` knows of a run when it starts.
struct RunStart {
  std::vector<std::string> argv;        ///< as given
  std::filesystem::path scene, dir;     ///< the scene script, the run's folder (run.json's)
  std::map<std::string, std::string> sets;
  int threads = 0;                      ///< the OpenMP threads it runs with (a rank's)
  int ranks = 1;                        ///< the MPI ranks it is split over
  std::filesystem::path resumed_from;   ///< --resume, empty when it starts afresh
};

/// DIR/run.json of a run: written with status "running" when the run starts, and again, with
/// the outcome, when it ends (also when it fails or is interrupted). Each write is atomic.
class RunRecord {
 public:
  /// Writes DIR/run.json; throws Error naming it.
  explicit RunRecord(RunStart start);
  /// `status`: "finished", "failed", "blew_up", "bad_usage" or "interrupted"; `reason`: why it ended so
  /// (the error message; empty when it finished). Throws Error naming the file.
  void finish(int exit_status, const std::string& status, const std::string& reason,
              const scene::SceneOutcome& outcome);

 private:
  void write(const std::string& status, std::optional<int> exit_status, const std::string& reason,
             const scene::SceneOutcome& outcome, bool ended);
  RunStart start_;
  std::string start_time_;  ///< ISO 8601, UTC
  double start_wall_;       ///< steady clock, s
  double start_cpu_;        ///< this process's CPU time (user + system), s
};

/// One result a run reported (firn.result).
struct RunResultValue {
  std::string name;
  double value = 0.0;  ///< NaN or infinite ones too
  std::string unit;
  std::string paper;   ///< the paper's value as the scene gives it, or empty
};

/// What DIR/run.json says of a finished (or failed) run: what `firn sweep` tabulates.
struct RunResults {
  std::string status;                   ///< "running", "finished", "failed", "blew_up", "bad_usage", "interrupted"
  std::optional<int> exit_status;       ///< none while "running" (or a run killed outright)
  std::string reason;                   ///< why it ended so; empty when it finished
  std::vector<RunResultValue> results;  ///< in the order the scene reported them
  std::int64_t steps = 0;
  std::optional<double> particle_steps_per_s;  ///< over its stepping time; none when it stepped nothing
  std::optional<double> timestep_fraction;     ///< the largest of its simulations; none when none ran
  std::optional<double> wall_s, cpu_s;
  long pid = -1;                        ///< the process that wrote it
};

/// Reads run_dir/run.json. Throws Error naming the file when it is missing or not a run record.
RunResults read_run_results(const std::filesystem::path& run_dir);

/// The file name of a run's record and of its log in its folder.
inline constexpr const char* run_record_name = "run.json";
inline constexpr const char* run_log_name = "log.txt";

}  // namespace firn::app
