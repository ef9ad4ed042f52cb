// The `firn` command line program: run, check, sweep, calibrate, report, info and doc.
// Exit codes: 0 ok, 1 the scene failed (doc: the output could not be written; sweep:
// a run failed; calibrate: a run failed or no root; report: no run.json, no python3 or
// matplotlib, the script failed; also standard output that cannot be
// written), 2 bad usage (also a --set key the scene does not declare, a folder refused), 130
// (SIGINT) or 143 (SIGTERM) stopped after a checkpoint or in the scene's Lua code.
#include "scene/doc.hpp"
#include "scene/schema.hpp"  // closest_match
#include "scene/scene.hpp"
#include "calibrate.hpp"
#include "ranks.hpp"
#include "report.hpp"
#include "run_folder.hpp"
#include "run_record.hpp"
#include "sweep.hpp"

#include <firn/build_info.hpp>
#include <firn/io.hpp>
#include <firn/plugin.hpp>

#include <CLI/CLI.hpp>

#include "passive_wait.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <tuple>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr int exit_scene_failed = 1;
constexpr int exit_bad_usage = 2;
// An interrupted run exits as a shell reports a process stopped by its signal: 128 + the signal
// (SIGINT 130, SIGTERM 143, SIGUSR1 138).
int exit_status_of(int signal) { return 128 + (signal > 0 ? signal : SIGINT); }
const char* signal_prefix(int signal) {
  return signal == SIGTERM ? "SIGTERM: " : signal == SIGUSR1 ? "SIGUSR1: " : "";
}

// SIGINT, SIGTERM (what batch systems send at a time limit) or SIGUSR1 (which mpirun passes on
// to every rank; SIGINT and SIGTERM it turns into a kill) asks the run to write a checkpoint and
// stop, and stops the scene's Lua code (an endless loop); a second one stops at once.
std::atomic<bool> interrupt_requested{false};
std::atomic<int> interrupt_signal{0};
extern "C" void on_interrupt(int signal) {
  if (interrupt_requested.exchange(true)) {
    // A second SIGTERM or SIGUSR1 is a batch system's, a launcher's or a dying parent's repeat
    // (a calibration's runs get one from the job and one when their parent ends): the checkpoint
    // goes on, and SIGKILL stops at once. A second Ctrl-C is the user's: stop now.
    if (signal != SIGINT) return;
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  interrupt_signal.store(signal);
  firn::scene::interrupt_scene_lua();
}

/// FIRN_PLUGIN_PATH entries, then beside the executable (build tree), then the
/// installed layout relative to it, then the configured install directory.
std::vector<fs::path> plugin_search_dirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("FIRN_PLUGIN_PATH")) {
    std::string_view rest = env;
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      const std::string_view entry = rest.substr(0, colon);
      if (!entry.empty()) dirs.emplace_back(entry);
      rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
    }
  }
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    dirs.push_back(exe.parent_path() / "plugins");
    dirs.push_back((exe.parent_path() / ".." / "lib" / "firn" / "plugins").lexically_normal());
  }
  dirs.emplace_back(firn::build_info().install_plugin_dir);
  std::vector<fs::path> unique;
  for (auto& d : dirs)
    if (std::find(unique.begin(), unique.end(), d) == unique.end()) unique.push_back(d);
  return unique;
}

void print_info(firn::PluginRegistry& registry) {
  const firn::BuildInfo b = firn::build_info();
  std::cout << "firn " << b.version << "\n"
            << "build: OpenMP " << (b.openmp ? "on (" + std::to_string(b.max_threads) + " threads)" : "off")
            << ", " << b.compiler << ", lane loops " << b.lane_loops << ", MPI "
            << (firn::built_with_mpi() ? "on (mpirun splits firn run)" : "off") << "\n"
            << "plugin search directories, in order (FIRN_PLUGIN_PATH first):\n";
  for (const auto& dir : registry.search_dirs()) {
    std::error_code error;
    std::cout << "  " << dir.string() << (fs::is_directory(dir, error) ? "" : "   (not there)") << "\n";
  }
  const auto plugins = registry.discover();
  std::cout << "plugins found: " << plugins.size() << "\n";
  for (const auto& plugin : plugins) {
    std::string summary;
    try {
      summary = registry.summary(plugin.name);
    } catch (const firn::Error& e) {
      summary = std::string("(cannot be loaded: ") + e.what() + ")";
    }
    std::cout << "  " << plugin.name << "   " << plugin.path.string() << "\n      " << summary << "\n";
  }
}

/// The cores this machine offers (at least 1).
unsigned machine_cores() { return std::max(1u, std::thread::hardware_concurrency()); }

/// --threads: 1 to 4 x the cores (more threads than cores only slow a run; far more exhaust
/// the OpenMP runtime).
CLI::Validator threads_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        long long n = 0;
        std::size_t used = 0;
        try {
          n = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || used == 0) return "expects a whole number of threads, got '" + text + "'";
        const long long most = 4LL * machine_cores();
        if (n < 1 || n > most)
          return "give 1 to " + std::to_string(most) + " threads, not " + text + " (this machine has " +
                 std::to_string(machine_cores()) + " cores; more threads than cores only slow a run)";
        return "";
      },
      "1..4xCORES");
}

/// --checkpoint-every: a finite number of minutes, 0 or more.
CLI::Validator minutes_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double x = 0;
        std::size_t used = 0;
        try {
          x = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || used == 0 || !std::isfinite(x) || x < 0)
          return "expects a finite number of minutes, 0 or more (0: no checkpoints), got '" + text + "'";
        return "";
      },
      "MINUTES");
}

/// Flushes standard output; false (with a message) when what was printed could not be written.
bool stdout_written() {
  errno = 0;
  std::cout.flush();  // through stdio (synced): an error sets errno and stdout's error flag
  if (std::fflush(stdout) == 0 && !std::ferror(stdout) && std::cout) return true;
  int error = errno;
  // The failed write may have been an earlier one, whose errno is gone: one byte more finds
  // the reason (the output is incomplete anyway).
  if (error == 0 && ::write(STDOUT_FILENO, "\n", 1) < 0) error = errno;
  std::cerr << "firn: cannot write to standard output" << (error ? std::string(": ") + std::strerror(error) : "")
            << " (what firn printed there, the results among it, is lost)" << std::endl;
  return false;
}

/// "key=value" pairs into a map; a malformed or repeated key is bad usage.
std::map<std::string, std::string> parse_sets(const std::vector<std::string>& sets) {
  std::map<std::string, std::string> parsed;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw CLI::ValidationError("--set", "expects key=value, got '" + s + "'");
    if (!parsed.emplace(s.substr(0, eq), s.substr(eq + 1)).second)
      throw CLI::ValidationError("--set", "key '" + s.substr(0, eq) + "' is given twice");
  }
  return parsed;
}

struct SceneCommand {
  std::string scene;
  std::vector<std::string> sets;
  std::string out;
  int threads = 0;
  double checkpoint_minutes = 10.0;
  std::string resume;
  bool overwrite = false;
  bool quiet = false, verbose = false;
  bool sandbox = false;
  bool force = false;
  bool report = false;
};

CLI::App* add_scene_command(CLI::App& app, const char* name, const char* description, SceneCommand& command) {
  CLI::App* sub = app.add_subcommand(name, description);
  sub->add_option("scene", command.scene, "the scene script (.lua)")->required()->check(CLI::ExistingFile);
  sub->add_option("--set", command.sets, "override a firn.params parameter, KEY=VALUE (repeatable)")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_flag("--force", command.force,
                "run values beyond a key's physical bounds (a radius above 10 m, ...: docs/scenes.md) with a "
                "warning instead of refusing them");
  return sub;
}

struct SweepCommand {
  std::string scene;
  std::vector<std::string> sets;
  std::string out;
  int jobs = 1;
  int threads = 0;
};

constexpr const char* sweep_footer = R"(Runs SCENE once per point of the grid (Cartesian product) of the --set value lists; a
--set with one value is a fixed override for every run. Each run is a child process
  firn run SCENE --set KEY=VALUE ... --out DIR/run_NNN --threads T --overwrite
with its record in DIR/run_NNN/run.json and what it printed in DIR/run_NNN/log.txt
(--overwrite: a sweep run again replaces its runs' files). The first --set varies slowest.

DIR/sweep.csv and DIR/sweep.md (a Markdown table), rewritten after each finished run,
have a row per run: run, the swept parameters, a column NAME_UNIT per result in the
run's run.json, wall_time_s (around the child process), particle_steps_per_s (all its
sim:run calls' particle-steps over their stepping time), timestep_fraction (time step /
critical step, the largest of its simulations), exit_status and error (the first line
of a failed run's error). See docs/sweep.md.

Exit status: 0 every run passed, 1 a run failed (the table is still written), 2 bad usage.
Example: firn sweep scenes/unconfined_compression.lua --set fidelity=smoke --set ratio=0.2,0.3 --jobs 2)";

CLI::App* add_sweep_command(CLI::App& app, SweepCommand& command) {
  CLI::App* sub = app.add_subcommand(
      "sweep", "Run a scene over a grid of --set values, a child process per run, and tabulate the results.");
  sub->add_option("scene", command.scene, "the scene script (.lua)")->required()->check(CLI::ExistingFile);
  sub->add_option("--set", command.sets,
                  "the values of a firn.params parameter, KEY=V1,V2,... (repeatable; one value: fixed for every run)")
      ->type_name("KEY=V1,V2,...")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--jobs,-j", command.jobs, "runs at once (default 1)")->check(CLI::Range(1, 1024));
  sub->add_option("--out", command.out,
                  "sweep folder: DIR/sweep.csv, DIR/sweep.md, DIR/run_NNN/ (default out/sweep_<scene stem>)")
      ->type_name("DIR");
  sub->add_option("--threads", command.threads,
                  "OpenMP threads of each run (default: the cores available / --jobs, at least 1)")
      ->check(threads_check());
  sub->footer(sweep_footer);
  return sub;
}

struct CalibrateCommand {
  std::string scene, param, target, range, seed_param = "seed", out;
  std::vector<std::string> sets;
  int seeds = 0, jobs = 1, threads = 0, max_points = 30;
  double tolerance = -1;
  bool no_plot = false;
};

constexpr const char* calibrate_footer = R"(Finds the value of --param in --range at which the result --target names reaches its
value, by Brent's method: each point is a child run (with --seeds K: K runs, seed = 1..K,
and their mean), DIR/run_NNN/ as in `firn sweep`. Stops when the result is within
--tolerance of the target or within the seed scatter (the standard error of the mean),
or when the bracket is inside that scatter. Prints the value +- its uncertainty (the
standard error carried through the local slope, and what is left of the search), and
writes DIR/calibrate.csv and calibrate.md (every run), calibrate_points.csv,
calibrate_result.csv and calibrate.png (scripts/plot_calibrate.py). A rerun into the same
folder reuses the runs that passed. See docs/calibrate.md.

Exit status: 0 found, 1 a run failed, the target is out of reach of the range, the result
is not monotone there or no convergence in --max-points, 2 bad usage.
Example: firn calibrate scenes/unconfined_compression.lua --param ratio --range 0.1,0.3
           --target compressive_strength=2kPa --seeds 2 --jobs 2 --set fidelity=fast)";

CLI::App* add_calibrate_command(CLI::App& app, CalibrateCommand& command) {
  CLI::App* sub = app.add_subcommand(
      "calibrate", "Find the value of a scene parameter at which a result reaches a target (Brent's method over runs).");
  sub->add_option("scene", command.scene, "the scene script (.lua)")->required()->check(CLI::ExistingFile);
  sub->add_option("--param", command.param, "the firn.params parameter to calibrate")->required()->type_name("NAME");
  sub->add_option("--target", command.target,
                  "the result and its target value, in the unit the scene prints it or without a unit")
      ->required()
      ->type_name("RESULT=VALUE[UNIT]");
  sub->add_option("--range", command.range, "where to search: the parameter's values at the bracket's ends")
      ->required()
      ->type_name("LO,HI");
  sub->add_option("--seeds", command.seeds, "runs a point, with the seed parameter = 1..K (default: one run, the scene's seed)")
      ->type_name("K")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--seed-param", command.seed_param, "the scene's seed parameter (default seed)")->type_name("NAME");
  sub->add_option("--tolerance", command.tolerance,
                  "stop when the result is this close to the target, in its unit (default 0.1 % of the target)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-points", command.max_points, "the most points to evaluate, the ends included (default 30)")
      ->check(CLI::Range(2, 10000));
  sub->add_option("--set", command.sets, "a fixed firn.params override for every run, KEY=VALUE (repeatable)")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--jobs,-j", command.jobs, "runs at once (default 1)")->check(CLI::Range(1, 1024));
  sub->add_option("--out", command.out,
                  "calibration folder: DIR/calibrate.csv, DIR/run_NNN/ ... (default out/calibrate_<scene stem>)")
      ->type_name("DIR");
  sub->add_option("--threads", command.threads,
                  "OpenMP threads of each run (default: the cores available / --jobs, at least 1)")
      ->check(CLI::Range(1, 4096));
  sub->add_flag("--no-plot", command.no_plot, "do not draw calibrate.png");
  sub->footer(calibrate_footer);
  return sub;
}

/// The calibrate command's options; a malformed --target, --range or --set is bad usage.
firn::app::CalibrateOptions calibrate_options(const CalibrateCommand& c) {
  firn::app::CalibrateOptions o;
  o.scene = c.scene;
  o.param = c.param;
  try {
    o.target = firn::app::parse_calibrate_target(c.target);
  } catch (const firn::app::CalibrateUsageError& e) {
    throw CLI::ValidationError("--target", e.what());
  }
  try {
    std::tie(o.lo, o.hi) = firn::app::parse_calibrate_range(c.range);
  } catch (const firn::app::CalibrateUsageError& e) {
    throw CLI::ValidationError("--range", e.what());
  }
  if (c.seeds > 0 && c.param == c.seed_param)
    throw CLI::ValidationError("--param", "'" + c.param + "' is the seed parameter that --seeds sets to 1..K");
  for (const auto& [key, value] : parse_sets(c.sets)) {
    if (key == c.param)
      throw CLI::ValidationError("--set", "'" + key + "' is the calibrated parameter (--param); it cannot be fixed");
    if (c.seeds > 0 && key == c.seed_param)
      throw CLI::ValidationError("--set", "'" + key + "' is set to 1..K by --seeds; give one or the other");
    o.sets.emplace_back(key, value);
  }
  o.seeds = c.seeds;
  o.seed_param = c.seed_param;
  o.tolerance = c.tolerance;
  o.max_points = c.max_points;
  o.out_dir = c.out;
  o.jobs = c.jobs;
  o.threads = c.threads;
  o.plot = !c.no_plot;
  return o;
}

int check_scene(const firn::scene::SceneOptions& options, firn::PluginRegistry& registry) {
  try {
    firn::scene::run_scene(options, registry);
  } catch (const firn::scene::BadUsage& e) {
    std::cerr << "firn: " << e.what() << std::endl;
    return exit_bad_usage;
  } catch (const std::exception& e) {
    std::cerr << "firn: " << e.what() << std::endl;
    stdout_written();
    return exit_scene_failed;
  }
  return stdout_written() ? 0 : exit_scene_failed;
}

/// `firn run`: locks and checks the run's folder, then runs the scene with its record
/// (run.json) and log (log.txt) in the folder (docs/output.md).
int run_scene_recorded(firn::scene::SceneOptions options, firn::PluginRegistry& registry, bool overwrite, bool quiet,
                       std::vector<std::string> argv, bool report) {
  // Over MPI ranks the others wait for rank 0's go-ahead: every return before the run tells them.
  const auto stop_ranks = [&](int status) {
    if (options.communicator) firn::app::share_go_ahead(*options.communicator, status);
    return status;
  };
  // The run's folder holds its record, log and checkpoint: --out, or out/<scene name>.
  const fs::path dir = options.out_dir.empty() ? fs::path("out") / options.path.stem() : options.out_dir;
  // Before the scene's set-up (a packing can take minutes): a folder that cannot be written.
  const std::string named = (options.out_dir.empty() ? "the output folder " : "--out ") + dir.string();
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) {
    std::cerr << "firn: " << named << ": cannot create the folder: " << error.message() << " (nothing was run)"
              << std::endl;
    return stop_ranks(exit_scene_failed);
  }
  try {
    firn::io::write_file_atomically(dir / ".firn_write_test", "");
    fs::remove(dir / ".firn_write_test", error);
  } catch (const std::exception& e) {
    std::cerr << "firn: " << named << ": cannot write there: " << e.what() << " (nothing was run)" << std::endl;
    return stop_ranks(exit_scene_failed);
  }
  // One run at a time in a folder; then its files are another run's only if it left them.
  std::optional<firn::app::FolderLock> lock;
  try {
    lock.emplace(dir);
    if (options.resume.empty()) firn::app::prepare_run_folder(dir, overwrite);
  } catch (const firn::app::FolderRefused& e) {
    std::cerr << "firn: " << e.what() << " (nothing was run)" << std::endl;
    return stop_ranks(exit_bad_usage);
  } catch (const std::exception& e) {
    std::cerr << "firn: " << e.what() << " (nothing was run)" << std::endl;
    return stop_ranks(exit_scene_failed);
  }

  std::optional<firn::app::OutputLog> log;
  std::optional<firn::app::RunRecord> record;
  firn::app::RunStart start;
  start.argv = std::move(argv);
  start.scene = options.path;
  start.dir = dir;
  start.sets = options.sets;
  start.threads = options.threads > 0 ? options.threads : firn::build_info().max_threads;
  start.ranks = options.communicator ? options.communicator->size() : 1;
  start.resumed_from = options.resume;
  try {
    log.emplace(dir / firn::app::run_log_name, !options.resume.empty());  // a resumed run's log goes on
    record.emplace(start);
  } catch (const std::exception& e) {
    std::cerr << "firn: " << e.what() << " (nothing was run)" << std::endl;
    return stop_ranks(exit_scene_failed);
  }
  if (quiet) options.progress = options.info = &log->log_only();
  if (options.verbose)
    std::cerr << "firn: " << firn::build_info().version << ", " << start.threads << " thread"
              << (start.threads == 1 ? "" : "s") << "; the record is " << (dir / firn::app::run_record_name).string()
              << ", the log " << (dir / firn::app::run_log_name).string() << std::endl;
  if (options.communicator) firn::app::share_go_ahead(*options.communicator, 0);

  firn::scene::SceneOutcome outcome;
  options.live = &outcome;
  int status = 0;
  std::string state = "finished", reason;
  try {
    firn::scene::run_scene(options, registry);
  } catch (const firn::scene::Interrupted& e) {
    const int signal = interrupt_signal.load();
    std::cerr << "firn: " << signal_prefix(signal) << e.what() << std::endl;
    status = exit_status_of(signal), state = "interrupted";
    reason = signal_prefix(signal) + std::string(e.what());
  } catch (const firn::scene::BadUsage& e) {
    std::cerr << "firn: " << e.what() << std::endl;
    status = exit_bad_usage, state = "bad_usage", reason = e.what();
  } catch (const std::exception& e) {
    std::cerr << "firn: " << e.what() << std::endl;
    status = exit_scene_failed, state = outcome.blew_up ? "blew_up" : "failed", reason = e.what();
  }
  // A result that is not a number is a run that computed nothing meaningful for it (a radius
  // of 1e200 gave ke = -nan with status 0): it fails, unless the scene says NaN is expected.
  if (status == 0)
    for (const auto& result : outcome.results)
      if (std::isnan(result.value) && !result.nan_expected) {
        reason = "result " + result.name + " is not a number (NaN): the run computed nothing meaningful for it; a "
                 "scene whose result may rightly be NaN says so with firn.result(name, value, unit, paper, true)";
        std::cerr << "firn: " << reason << std::endl;
        status = exit_scene_failed, state = "failed";
        break;
      }
  try {
    record->finish(status, state, reason, outcome);
  } catch (const std::exception& e) {
    std::cerr << "firn: the run's record was not written: " << e.what() << std::endl;
    if (status == 0) status = exit_scene_failed;
  }
  if (!stdout_written() && status == 0) status = exit_scene_failed;
  if (report) {  // --report: whatever the run's status; a report that fails only warns
    log.reset();  // what the report prints is not the run's
    firn::app::report_after_run(dir, std::cerr);
  }
  // Over MPI ranks a failed run ends the others too (they may be waiting for this rank); an
  // interrupted one stopped on every rank at the same step.
  if (status != 0 && state != "interrupted" && options.communicator && options.communicator->size() > 1)
    options.communicator->abort(status);
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  // A build without MPI runs one process: under mpirun -np N it would run the same scene N times
  // over, every copy writing the same folder. Refuse before anything runs.
  if (const int ranks = firn::launcher_job_size(); ranks > 1 && !firn::built_with_mpi()) {
    std::cerr << "firn: started as one of " << ranks << " MPI processes (mpirun, srun), but this build of firn has "
              << "no MPI: the " << ranks << " copies would each run the whole scene into the same folder. Run it "
              << "without mpirun (one process, --threads for the cores), or with -np 1 (nothing was run)" << std::endl;
    return exit_bad_usage;
  }
  // With MPI, mpirun's processes are the ranks of one run (firn run only).
  std::shared_ptr<firn::Communicator> ranks;
  try {
    ranks = firn::app::start_ranks(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "firn: " << e.what() << std::endl;
    return exit_scene_failed;
  }
  firn::app::prefer_passive_openmp_wait(argv);
  CLI::App app{"Firn: discrete element simulation of snow and tools.", "firn"};
  app.set_version_flag("--version", firn::build_info().version);
  app.require_subcommand(1);

  SceneCommand command;
  CLI::App* run = add_scene_command(app, "run", "Run a scene script.", command);
  run->add_option("--threads", command.threads, "OpenMP threads (default: OpenMP's choice)")->check(threads_check());
  run->add_option("--out", command.out, "output folder, replacing the one the scene names");
  run->add_option("--checkpoint-every", command.checkpoint_minutes,
                  "minutes of wall time between checkpoints (OUT/checkpoint.firn) inside sim:run; 0: none (default 10)")
      ->type_name("MINUTES")
      ->check(minutes_check());
  run->add_option("--resume", command.resume,
                  "continue the run whose checkpoint is in DIR (its output folder) or in the file DIR; give the "
                  "same scene, --set values and --out")
      ->type_name("DIR");
  run->add_flag("--overwrite", command.overwrite,
                "replace the files of an earlier run in the output folder (a checkpoint too); without it a run into "
                "a folder holding another run's files refuses")
      ->excludes("--resume");
  CLI::Option* quiet = run->add_flag("-q,--quiet", command.quiet,
                                     "print only the results, the scene's own lines, warnings and errors (log.txt "
                                     "still gets everything)");
  run->add_flag("--sandbox", command.sandbox,
                "run a scene from elsewhere restricted: no os.execute, io.popen, package.loadlib or debug, and the "
                "scene's Lua opens files only below its own folder and the output folder (firn check always does)");
  run->add_flag("-v,--verbose", command.verbose,
                "also print where the record and log go, and a line at each sim:run saying what it runs")
      ->excludes(quiet);
  run->add_flag("--report", command.report,
                "after the run, whatever its status, write OUT/report.html (as `firn report OUT` does); a report "
                "that fails only warns");
  run->footer("The output folder (--out, or out/<scene name>) gets run.json (the run's record) and log.txt "
              "(everything it printed); see docs/output.md. Ctrl-C (SIGINT) writes a checkpoint and stops (exit "
              "status 130); a second Ctrl-C stops at once. See docs/checkpoints.md.");
  CLI::App* check = add_scene_command(app, "check", "Check a scene: report what it would run, step nothing.", command);
  check->add_option("--out", command.out, "the output folder a run would have (the series listed are named in it)");
  SweepCommand sweep_command;
  CLI::App* sweep = add_sweep_command(app, sweep_command);
  CalibrateCommand calibrate_command;
  CLI::App* calibrate = add_calibrate_command(app, calibrate_command);
  std::string report_dir;
  bool report_no_render = false;
  CLI::App* report = app.add_subcommand(
      "report", "Write a run's report.html: its results against the paper, plots of its records, its last frame "
                "and its parameters.");
  report->add_option("out", report_dir, "the run's folder (its --out), holding run.json")->required()->type_name("OUT");
  report->add_flag("--no-render", report_no_render, "leave out the last frame (ParaView's pvpython renders it)");
  report->footer("Writes OUT/report.html and its pictures in OUT/report/ (scripts/report.py, python3 with "
                 "matplotlib): a page that opens in a browser without a network. The last frame is rendered by "
                 "scripts/render.py when pvpython is on the PATH (under xvfb-run without a DISPLAY); the page says "
                 "why when it is not. See docs/output.md, \"The report\".\n\nExit status: 0 written, 1 no run.json in "
                 "OUT, no python3 or matplotlib, or the script failed.");
  CLI::App* info = app.add_subcommand("info", "Version, build options, plugin directories and plugins found.");
  CLI::App* doc = app.add_subcommand("doc", "Print the scene reference (Markdown) generated from the schema");

  // A word that names no command: say so (CLI11 would only say that a command is required).
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      const std::string close = firn::scene::closest_match(argv[1], names);
      std::string list;
      for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
      std::cerr << "firn: unknown command '" << argv[1] << "'"
                << (close.empty() ? "" : " (did you mean '" + close + "'?)") << "; the commands: " << list
                << "\nRun with --help for more information." << std::endl;
      return exit_bad_usage;
    }
  }

  firn::scene::SceneOptions options;
  firn::app::SweepOptions sweep_options;
  firn::app::CalibrateOptions calibrate_options_;
  try {
    app.parse(argc, argv);
    options.sets = parse_sets(command.sets);
    if (sweep->parsed()) {
      try {
        sweep_options.params = firn::app::parse_sweep_sets(sweep_command.sets);
      } catch (const firn::app::SweepUsageError& e) {
        throw CLI::ValidationError("--set", e.what());
      }
    }
    if (calibrate->parsed()) calibrate_options_ = calibrate_options(calibrate_command);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the help, the version or the error
    return code == 0 ? 0 : exit_bad_usage;
  }

  if (ranks && ranks->size() > 1 && !run->parsed()) {
    if (ranks->rank() == 0)
      std::cerr << "firn: only `firn run` is split over MPI ranks; start `firn " << argv[1]
                << "` without mpirun (one process, --threads for the cores); nothing was run" << std::endl;
    return exit_bad_usage;
  }
  if (doc->parsed()) {
    std::cout << firn::scene::scene_reference_markdown() << std::flush;
    if (!std::cout) {
      std::cerr << "firn: doc: cannot write the output" << std::endl;
      return exit_scene_failed;
    }
    return 0;
  }
  if (sweep->parsed()) {
    sweep_options.scene = sweep_command.scene;
    sweep_options.out_dir = sweep_command.out;
    sweep_options.jobs = sweep_command.jobs;
    sweep_options.threads = sweep_command.threads;
    sweep_options.command_line = firn::app::shell_command_line(argc, argv);
    try {
      const int status = firn::app::run_sweep(sweep_options, std::cout);
      return stdout_written() ? status : exit_scene_failed;
    } catch (const std::exception& e) {
      std::cerr << "firn: sweep: " << e.what() << std::endl;
      return exit_scene_failed;
    }
  }
  if (calibrate->parsed()) {
    calibrate_options_.command_line = firn::app::shell_command_line(argc, argv);
    try {
      return firn::app::run_calibrate(calibrate_options_, std::cout);
    } catch (const std::exception& e) {
      std::cerr << "firn: calibrate: " << e.what() << std::endl;
      return exit_scene_failed;
    }
  }
  if (report->parsed()) return firn::app::write_report(report_dir, !report_no_render, std::cerr);
  firn::PluginRegistry registry(plugin_search_dirs());
  if (info->parsed()) {
    print_info(registry);
    return stdout_written() ? 0 : exit_scene_failed;
  }
  options.path = command.scene;
  options.out_dir = command.out;
  options.threads = command.threads;
  options.check_only = check->parsed();
  options.sandbox = command.sandbox;
  options.force = command.force;
  options.checkpoint_minutes = command.checkpoint_minutes;
  options.resume = command.resume;
  options.interrupt = &interrupt_requested;
  options.interrupt_signal = &interrupt_signal;
  if (options.check_only) return check_scene(options, registry);
  for (int signal : {SIGINT, SIGTERM, SIGUSR1}) std::signal(signal, on_interrupt);
  options.verbose = command.verbose;
  if (ranks) {
    options.communicator = ranks;
    if (ranks->rank() != 0) return firn::app::run_scene_on_other_rank(options, registry, exit_status_of);
    std::cerr << "firn: " << ranks->size() << " MPI rank" << (ranks->size() == 1 ? "" : "s") << " x "
              << (options.threads > 0 ? options.threads : firn::build_info().max_threads)
              << " thread(s); SIGUSR1 to mpirun (or SIGTERM to the ranks) checkpoints and stops" << std::endl;
  }
  return run_scene_recorded(options, registry, command.overwrite, command.quiet,
                            std::vector<std::string>(argv, argv + argc), command.report);
}
