// `firn sweep`: the grid, the child processes (fork, exec of /proc/self/exe, waitpid),
// reading back each run's record (its run.json), and the table (docs/sweep.md).
#include "sweep.hpp"

#include "run_record.hpp"
#include "scene/scene.hpp"

#include <firn/io.hpp>
#include <firn/types.hpp>

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace firn::app {

namespace {

using Clock = std::chrono::steady_clock;

std::string format(const char* spec, double x) {
  char text[48];
  std::snprintf(text, sizeof text, spec, x);
  return text;
}

bool starts_with(const std::string& s, std::string_view prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

/// One result of a run, its value in the shortest form that reads back the same (inf, nan).
struct RunResult {
  std::string name;   ///< with _2, _3, ... when a run reports the same name again
  std::string value;
  std::string unit;
};

struct Run {
  int number = 0;                   ///< 1-based
  std::vector<std::string> values;  ///< one per SweepParam
  fs::path dir;
  pid_t pid = -1;
  Clock::time_point started;
  bool finished = false;
  double wall_s = 0.0;
  int exit_status = 0;  ///< 128 + N when killed by signal N, as a shell reports it
  std::string error;    ///< the first line of the error of a failed run
  std::vector<RunResult> results;
  std::optional<double> particle_steps_per_s;  ///< over all its sim:run calls
  std::optional<double> timestep_fraction;     ///< the largest of its simulations
  fs::path console;                            ///< what it printed, kept when it left no record
};

// ------------------------------------------------------------ what a run reports

std::string first_line(const std::string& text) { return trim(text.substr(0, text.find('\n'))); }

std::string shortest(double x) {
  char text[32];
  const auto r = std::to_chars(text, text + sizeof text, x);
  return std::string(text, r.ptr);
}

/// What a child printed before it had a record (bad usage, a refused folder): its last
/// `firn: ` line, or its last line.
std::string last_error_line(const fs::path& console) {
  std::ifstream in(console);
  std::string line, last_firn_line, last_line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (starts_with(line, "firn: ")) last_firn_line = line.substr(6);
    if (!trim(line).empty() && !starts_with(line, "Run with --help")) last_line = trim(line);
  }
  return !last_firn_line.empty() ? last_firn_line : last_line;
}

/// The run's results, rates, time step and error, from its record (DIR/run_NNN/run.json);
/// from what it printed (`console`) when it wrote none. Returns whether the record was read.
bool read_run(Run& run, const fs::path& console) {
  std::optional<RunResults> record;
  try {
    record = read_run_results(run.dir);
    if (record->pid != run.pid) record.reset();  // an earlier sweep's record: this run never started
  } catch (const std::exception&) {
  }
  if (record) {
    std::map<std::string, int> seen;
    for (const auto& r : record->results) {
      RunResult result{r.name, shortest(r.value), r.unit};
      const int count = ++seen[result.name];
      if (count > 1) result.name += "_" + std::to_string(count);
      run.results.push_back(std::move(result));
    }
    run.particle_steps_per_s = record->particle_steps_per_s;
    run.timestep_fraction = record->timestep_fraction;
  }
  if (run.exit_status != 0 && run.error.empty()) {
    run.error = record && !record->reason.empty() ? first_line(record->reason) : last_error_line(console);
    if (run.error.empty()) run.error = "exit status " + std::to_string(run.exit_status) + ", nothing printed";
  }
  return record.has_value();
}

// ------------------------------------------------------------ child processes

/// DIR/.run_NNN.console: what a run prints, until the sweep has read its record.
fs::path console_file(const fs::path& dir, const Run& run) {
  std::string name = ".";
  name += run.dir.filename().string();
  name += ".console";
  return dir / name;
}

std::string run_dir_name(int number, int runs) {
  const int width = std::max(3, static_cast<int>(std::to_string(runs).size()));
  std::string digits = std::to_string(number);
  return "run_" + std::string(static_cast<std::size_t>(std::max(0, width - static_cast<int>(digits.size()))), '0') +
         digits;
}

/// Starts `/proc/self/exe ARGS...` with stdout and stderr into `log` and stdin from
/// /dev/null. Returns the pid, or -1 with `error` set.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log, std::string& error) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    error = "cannot write " + log.string() + ": " + std::strerror(errno);
    return -1;
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t parent = ::getpid();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec. It ends with the sweep.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    ::execv("/proc/self/exe", argv.data());
    constexpr char message[] = "firn: sweep: cannot execute /proc/self/exe\n";
    [[maybe_unused]] const auto written = ::write(STDERR_FILENO, message, sizeof message - 1);
    ::_exit(127);
  }
  const int fork_errno = errno;
  ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) {
    error = std::string("cannot start a process: ") + std::strerror(fork_errno);
    return -1;
  }
  return pid;
}

// ------------------------------------------------------------ the table

struct Column {
  std::string header;
  std::string result_name, result_unit;  ///< for a result column
};

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

Table make_table(const std::vector<SweepParam>& params, const std::vector<Run>& runs) {
  std::vector<std::string> fixed_head{"run"};
  std::vector<std::size_t> swept;
  for (std::size_t k = 0; k < params.size(); ++k)
    if (params[k].swept()) swept.push_back(k), fixed_head.push_back(params[k].key);
  const std::vector<std::string> tail{"wall_time_s", "particle_steps_per_s", "timestep_fraction", "exit_status",
                                      "error"};
  std::set<std::string> taken(fixed_head.begin(), fixed_head.end());
  taken.insert(tail.begin(), tail.end());

  // A column per result name and unit, in the order the runs (by number) first report them.
  std::vector<std::pair<std::string, std::string>> result_keys;
  for (const auto& run : runs) {
    if (!run.finished) continue;
    for (const auto& r : run.results)
      if (std::find(result_keys.begin(), result_keys.end(), std::pair(r.name, r.unit)) == result_keys.end())
        result_keys.emplace_back(r.name, r.unit);
  }
  std::vector<std::string> result_heads;
  for (const auto& [name, unit] : result_keys) {
    std::string head = scene::column_name(name, unit);  // the rule of every Firn table
    if (taken.count(head)) head = "result_" + head;
    while (taken.count(head)) head += "_";
    taken.insert(head);
    result_heads.push_back(head);
  }

  Table table;
  table.header = fixed_head;
  table.header.insert(table.header.end(), result_heads.begin(), result_heads.end());
  table.header.insert(table.header.end(), tail.begin(), tail.end());
  for (const auto& run : runs) {
    if (!run.finished) continue;
    std::vector<std::string> row{std::to_string(run.number)};
    for (const std::size_t k : swept) row.push_back(run.values[k]);
    for (const auto& key : result_keys) {
      const auto found = std::find_if(run.results.begin(), run.results.end(),
                                      [&](const RunResult& r) { return r.name == key.first && r.unit == key.second; });
      row.push_back(found == run.results.end() ? std::string() : found->value);
    }
    row.push_back(format("%.3f", run.wall_s));
    row.push_back(run.particle_steps_per_s ? format("%.4g", *run.particle_steps_per_s) : std::string());
    row.push_back(run.timestep_fraction ? format("%.4g", *run.timestep_fraction) : std::string());
    row.push_back(std::to_string(run.exit_status));
    row.push_back(run.error);
    table.rows.push_back(std::move(row));
  }
  return table;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string quoted = "\"";
  for (const char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string to_csv(const Table& table) {
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t k = 0; k < cells.size(); ++k) out << (k ? "," : "") << csv_field(cells[k]);
    out << "\n";
  };
  line(table.header);
  for (const auto& row : table.rows) line(row);
  return out.str();
}

std::string md_cell(const std::string& s) {
  std::string text;
  for (const char c : s) {
    if (c == '|') text += "\\|";
    else if (c == '\n' || c == '\r') text += ' ';
    else text += c;
  }
  return text;
}

std::string to_markdown(const Table& table, const SweepOptions& options, const fs::path& dir, int runs,
                        int passed, int failed) {
  std::ostringstream out;
  out << "# Sweep of " << options.scene.filename().string() << "\n\n";
  if (!options.command_line.empty()) out << "`" << options.command_line << "`\n\n";
  std::vector<std::string> fixed;
  for (const auto& p : options.params)
    if (!p.swept()) fixed.push_back(p.key + "=" + p.values.front());
  out << passed + failed << " of " << runs << " runs finished: " << passed << " passed, " << failed << " failed.";
  if (!fixed.empty()) {
    out << " Fixed for every run:";
    for (std::size_t k = 0; k < fixed.size(); ++k) out << (k ? ", " : " ") << "`" << fixed[k] << "`";
    out << ".";
  }
  out << " Each run's output, record and log are in `" << (dir / "run_NNN").string()
      << "/` (`run.json`, `log.txt`).\n\n";
  auto line = [&](const std::vector<std::string>& cells) {
    out << "|";
    for (const auto& c : cells) out << " " << md_cell(c) << " |";
    out << "\n";
  };
  line(table.header);
  out << "|";
  for (std::size_t k = 0; k < table.header.size(); ++k) out << (table.header[k] == "error" ? " --- |" : " ---: |");
  out << "\n";
  for (const auto& row : table.rows) line(row);
  return out.str();
}

std::string describe_values(const std::vector<SweepParam>& params, const Run& run) {
  std::string text;
  for (std::size_t k = 0; k < params.size(); ++k)
    if (params[k].swept()) text += (text.empty() ? "" : ", ") + params[k].key + "=" + run.values[k];
  return text.empty() ? "" : " (" + text + ")";
}

std::string describe_results(const Run& run) {
  std::string text;
  for (const auto& r : run.results)
    text += (text.empty() ? "" : ", ") + r.name + " = " + format("%.6g", std::strtod(r.value.c_str(), nullptr)) +
            (r.unit.empty() || r.unit == "-" ? "" : " " + r.unit);  // 6 digits here; the table has them all
  return text;
}

std::string signal_name(int sig) {
  const char* name = ::strsignal(sig);
  return name ? name : "unknown signal";
}

}  // namespace

// ------------------------------------------------------------ public

std::vector<SweepParam> parse_sweep_sets(const std::vector<std::string>& sets) {
  std::vector<SweepParam> params;
  long runs = 1;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw SweepUsageError("expects KEY=V1,V2,..., got '" + s + "' (no '=')");
    if (eq == 0) throw SweepUsageError("expects KEY=V1,V2,..., got '" + s + "' (no key)");
    SweepParam param{s.substr(0, eq), {}};
    const std::string list = s.substr(eq + 1);
    if (list.empty()) throw SweepUsageError("key '" + param.key + "' has an empty value list in '" + s + "'");
    std::size_t start = 0;
    while (true) {
      const auto comma = list.find(',', start);
      std::string value = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (value.empty()) throw SweepUsageError("key '" + param.key + "' has an empty value in '" + s + "'");
      param.values.push_back(std::move(value));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    for (const auto& p : params)
      if (p.key == param.key) throw SweepUsageError("key '" + param.key + "' is given twice");
    runs = std::min(runs * static_cast<long>(param.values.size()), 1000L * max_sweep_runs);  // no overflow
    params.push_back(std::move(param));
  }
  if (runs > max_sweep_runs) {
    std::string shape;
    for (const auto& p : params) shape += (shape.empty() ? "" : " x ") + std::to_string(p.values.size());
    throw SweepUsageError("the grid has " + shape + (runs == 1000L * max_sweep_runs ? " (too many)" : " = " + std::to_string(runs)) +
                          " runs, more than the " + std::to_string(max_sweep_runs) + " a sweep may have");
  }
  return params;
}

fs::path default_sweep_dir(const fs::path& scene) { return fs::path("out") / ("sweep_" + scene.stem().string()); }

int default_threads_per_run(int jobs) {
  cpu_set_t set;
  CPU_ZERO(&set);
  int cores = ::sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 0;
  if (cores <= 0) cores = static_cast<int>(std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN)));
  return std::max(1, cores / std::max(1, jobs));
}

std::string shell_command_line(int argc, char** argv) {
  std::string line = "firn";
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    const bool plain = !arg.empty() && arg.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                             "0123456789_./=,:+-@%") == std::string::npos;
    if (plain) {
      line += " " + arg;
      continue;
    }
    std::string quoted = "'";
    for (const char c : arg) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += " " + quoted + "'";
  }
  return line;
}

int run_sweep(const SweepOptions& options, std::ostream& out) {
  const fs::path dir = options.out_dir.empty() ? default_sweep_dir(options.scene) : options.out_dir;
  const int jobs = std::max(1, options.jobs);
  const int threads = options.threads > 0 ? options.threads : default_threads_per_run(jobs);
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) {
    out << std::flush;
    std::cerr << "firn: sweep: cannot create the folder '" << dir.string() << "': " << error.message() << std::endl;
    return 1;
  }

  // The grid: the first --set varies slowest.
  std::vector<Run> runs;
  std::size_t total = 1;
  for (const auto& p : options.params) total *= p.values.size();
  for (std::size_t n = 0; n < total; ++n) {
    Run run;
    run.number = static_cast<int>(n) + 1;
    std::size_t rest = n;
    run.values.resize(options.params.size());
    for (std::size_t k = options.params.size(); k-- > 0;) {
      const auto& values = options.params[k].values;
      run.values[k] = values[rest % values.size()];
      rest /= values.size();
    }
    run.dir = dir / run_dir_name(run.number, static_cast<int>(total));
    runs.push_back(std::move(run));
  }

  std::string shape;
  for (const auto& p : options.params)
    if (p.swept()) shape += (shape.empty() ? "" : " x ") + p.key;
  std::string counts;
  for (const auto& p : options.params)
    if (p.swept()) counts += (counts.empty() ? "" : " x ") + std::to_string(p.values.size());
  out << "sweep: " << total << " run" << (total == 1 ? "" : "s") << " of " << options.scene.string();
  if (shape.find(" x ") != std::string::npos) out << " (" << shape << ": " << counts << ")";
  else if (!shape.empty()) out << " (" << total << " values of " << shape << ")";
  out << ", " << std::min<std::size_t>(static_cast<std::size_t>(jobs), total) << " at a time, " << threads
      << " thread" << (threads == 1 ? "" : "s") << " each, into " << dir.string() << std::endl;

  int passed = 0, failed = 0;
  bool table_failed = false;
  auto write_tables = [&] {
    const Table table = make_table(options.params, runs);
    try {
      io::write_file_atomically(dir / "sweep.csv", to_csv(table));
      io::write_file_atomically(dir / "sweep.md",
                                to_markdown(table, options, dir, static_cast<int>(total), passed, failed));
    } catch (const std::exception& e) {
      if (!table_failed) std::cerr << "firn: sweep: " << e.what() << std::endl;
      table_failed = true;
    }
  };
  write_tables();  // the header alone: an older table of this folder is not mistaken for this sweep's

  auto finish = [&](Run& run) {
    run.finished = true;
    // The run's own log.txt has what it printed once it had a record; the console copy goes
    // then, and stays (DIR/run_NNN.console.txt) when it had none.
    const fs::path console = console_file(dir, run);
    std::error_code rm_error;
    if (read_run(run, console)) {
      fs::remove(console, rm_error);
    } else if (fs::exists(console, rm_error)) {
      run.console = dir / (run.dir.filename().string() + ".console.txt");
      fs::rename(console, run.console, rm_error);
      if (rm_error) run.console = console;
    }
    (run.exit_status == 0 ? passed : failed) += 1;
    write_tables();
    out << "sweep: run " << run.number << "/" << total << describe_values(options.params, run);
    if (run.exit_status == 0) {
      const std::string results = describe_results(run);
      out << " done in " << format("%.1f", run.wall_s) << " s" << (results.empty() ? "" : ": " + results);
    } else {
      out << " failed (exit status " << run.exit_status << ") in " << format("%.1f", run.wall_s) << " s: " << run.error;
    }
    out << std::endl;
  };

  std::error_code exe_error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", exe_error);
  std::size_t next = 0, running = 0;
  while (next < runs.size() || running > 0) {
    while (running < static_cast<std::size_t>(jobs) && next < runs.size()) {
      Run& run = runs[next++];
      std::vector<std::string> args{exe_error ? std::string("firn") : exe.string(), "run", options.scene.string()};
      for (std::size_t k = 0; k < options.params.size(); ++k)
        args.insert(args.end(), {"--set", options.params[k].key + "=" + run.values[k]});
      // --overwrite: a sweep run again into its folder replaces its runs' earlier files.
      args.insert(args.end(), {"--out", run.dir.string(), "--threads", std::to_string(threads), "--overwrite"});
      std::string why;
      std::error_code dir_error;
      fs::create_directories(run.dir, dir_error);
      run.started = Clock::now();
      if (dir_error) why = "cannot create the folder '" + run.dir.string() + "': " + dir_error.message();
      else run.pid = spawn(args, console_file(dir, run), why);
      if (run.pid < 0) {
        run.exit_status = 127;
        run.error = "sweep: " + why;
        finish(run);
        continue;
      }
      ++running;
    }
    if (running == 0) continue;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    const Clock::time_point ended = Clock::now();
    if (pid < 0) {
      if (errno == EINTR) continue;
      // No child left to wait for (should not happen): the runs still marked running failed.
      for (auto& run : runs)
        if (run.pid > 0 && !run.finished) {
          run.exit_status = 127;
          run.error = std::string("sweep: lost the process: ") + std::strerror(errno);
          finish(run);
        }
      running = 0;
      continue;
    }
    const auto found = std::find_if(runs.begin(), runs.end(), [&](const Run& r) { return r.pid == pid && !r.finished; });
    if (found == runs.end()) continue;
    --running;
    Run& run = *found;
    run.wall_s = std::chrono::duration<double>(ended - run.started).count();
    if (WIFEXITED(status)) {
      run.exit_status = WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
      run.exit_status = 128 + WTERMSIG(status);
      run.error = "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + signal_name(WTERMSIG(status)) + ")";
    }
    finish(run);
  }

  out << "sweep: " << total << " run" << (total == 1 ? "" : "s") << ": " << passed << " passed, " << failed
      << " failed; table in " << (dir / "sweep.csv").string() << " and " << (dir / "sweep.md").string() << std::endl;
  for (const auto& run : runs)
    if (run.exit_status != 0)
      out << "sweep: run " << run.number << " failed: see "
          << (run.console.empty() ? run.dir / "log.txt" : run.console).string() << "\n";
  out << std::flush;
  return failed > 0 || table_failed ? 1 : 0;
}

}  // namespace firn::app
