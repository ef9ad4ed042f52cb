// Child `firn` processes and the table of their results, shared by `firn sweep` and
// `firn calibrate` (child_runs.hpp).
#include "child_runs.hpp"

#include "run_record.hpp"
#include "scene/scene.hpp"
#include "scene/schema.hpp"  // format_number: the shortest text that reads back the same

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace firn::app {

namespace {

using Clock = std::chrono::steady_clock;

bool starts_with(const std::string& s, std::string_view prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

/// The number that follows `marker` in `line`, if any.
std::optional<double> number_after(const std::string& line, std::string_view marker) {
  const auto at = line.find(marker);
  if (at == std::string::npos) return std::nullopt;
  const char* begin = line.c_str() + at + marker.size();
  char* end = nullptr;
  const double x = std::strtod(begin, &end);
  if (end == begin) return std::nullopt;
  return x;
}

bool is_progress_line(const std::string& line) {
  return starts_with(line, "firn: t = ") || starts_with(line, "firn: ran ") || starts_with(line, "firn: warning:") ||
         (starts_with(line, "firn: ") && line.find(" x critical ") != std::string::npos);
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
    // The child: only async-signal-safe calls until exec. It ends with its parent.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    ::execv("/proc/self/exe", argv.data());
    constexpr char message[] = "firn: cannot execute /proc/self/exe\n";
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

std::string signal_name(int sig) {
  const char* name = ::strsignal(sig);
  return name ? name : "unknown signal";
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string quoted = "\"";
  for (const char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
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

}  // namespace

std::string format_number(const char* spec, double x) {
  char text[48];
  std::snprintf(text, sizeof text, spec, x);
  return text;
}

// ------------------------------------------------------------ the run's log

std::optional<RunResult> parse_result_line(const std::string& line) {
  constexpr std::string_view prefix = "result ";
  if (!starts_with(line, prefix)) return std::nullopt;
  const auto eq = line.find(" = ", prefix.size());
  if (eq == std::string::npos) return std::nullopt;
  RunResult result;
  result.name = line.substr(prefix.size(), eq - prefix.size());
  const auto value_start = eq + 3;
  const auto value_end = std::min(line.find(' ', value_start), line.size());
  result.value = line.substr(value_start, value_end - value_start);
  std::string unit = value_end < line.size() ? line.substr(value_end + 1) : std::string();
  const auto paper = unit.find("   (paper: ");
  if (paper != std::string::npos) unit.resize(paper);
  result.unit = trim(unit);
  if (result.name.empty() || result.value.empty()) return std::nullopt;
  return result;
}

namespace {

/// A `firn run` child, or one reused from an earlier calibration (no arguments): anything but a `firn check`.
bool is_run(const ChildRun& run) { return run.args.empty() || run.args[0] != "check"; }

/// Where a `firn run` child's stdout and stderr go, DIR/.run_NNN.console, beside its folder:
/// the child writes its own log.txt (both streams) in the folder once it has a record.
fs::path console_file(const ChildRun& run) {
  std::string name(1, '.');  // appended in steps: GCC 12 warns falsely (-Wrestrict) on "." + std::string
  name += run.dir.filename().string();
  name += ".console";
  return run.dir.parent_path() / name;
}

/// What a child prints to: the console file of a `firn run`, DIR/log.txt of a `firn check`
/// (which writes no log of its own).
fs::path output_file(const ChildRun& run) { return is_run(run) ? console_file(run) : run.dir / "log.txt"; }

/// Reads what a child printed: its `result` lines, rates and time step, the results a
/// `firn check` lists, and (for a failed run) its error.
void read_printed(ChildRun& run, const fs::path& file) {
  std::ifstream in(file);
  std::string line, last_firn_line, last_line;
  std::map<std::string, int> seen;
  double particle_steps = 0.0, stepping_s = 0.0;
  bool ran = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (auto result = parse_result_line(line)) {
      const int count = ++seen[result->name];
      if (count > 1) result->name.append(1, '_').append(std::to_string(count));
      run.results.push_back(std::move(*result));
      continue;
    }
    if (starts_with(line, "firn: ran ")) {
      // firn: ran N steps to t = T s in W s (R steps/s, P particle-steps/s)
      const auto wall = number_after(line, " s in ");
      const auto rate = number_after(line, " steps/s, ");
      if (wall && rate) {
        particle_steps += *wall * *rate;
        stepping_s += *wall;
        ran = true;
      }
    } else if (starts_with(line, "firn: ") && line.find(" x critical ") != std::string::npos) {
      // firn: N particles, B bonds; time step X s = F x critical C s (limited by ...)
      if (const auto fraction = number_after(line, " s = "))
        run.timestep_fraction = std::max(run.timestep_fraction.value_or(*fraction), *fraction);
    } else if (starts_with(line, "check: results it reports: ")) {
      std::string list = line.substr(std::string_view("check: results it reports: ").size());
      run.check_results.clear();
      if (trim(list) != "none") {
        std::size_t start = 0;
        while (start <= list.size()) {
          const auto comma = list.find(", ", start);
          const std::string name = trim(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
          if (!name.empty() && std::find(run.check_results.begin(), run.check_results.end(), name) == run.check_results.end())
            run.check_results.push_back(name);
          if (comma == std::string::npos) break;
          start = comma + 2;
        }
      }
    }
    if (starts_with(line, "firn: ") && !is_progress_line(line)) last_firn_line = line.substr(6);
    if (!trim(line).empty() && !is_progress_line(line) && !starts_with(line, "Run with --help"))
      last_line = trim(line);
  }
  if (ran) run.particle_steps_per_s = stepping_s > 0 ? particle_steps / stepping_s : 0.0;
  if (run.exit_status != 0 && run.error.empty()) {
    // `firn run` prints its error last, as `firn: MESSAGE` (continued on further lines).
    run.error = !last_firn_line.empty() ? last_firn_line
                : !last_line.empty()    ? last_line
                                        : "exit status " + std::to_string(run.exit_status) + ", nothing printed";
  }
}

}  // namespace

void read_run_log(ChildRun& run) {
  if (!is_run(run)) return read_printed(run, output_file(run));
  // A `firn run`: its record (run.json), when it wrote one in this attempt (its process id);
  // a run reused from an earlier calibration (pid -1) takes the record it left.
  std::optional<RunResults> record;
  try {
    record = read_run_results(run.dir);
    if (run.pid > 0 && record->pid != run.pid) record.reset();
  } catch (const std::exception&) {
  }
  const fs::path console = console_file(run);
  std::error_code error;
  if (!record) {
    // No record (bad usage, a refused folder): what it printed is all there is, kept beside it.
    if (fs::exists(console, error)) {
      run.console = run.dir.parent_path() / (run.dir.filename().string() + ".console.txt");
      fs::rename(console, run.console, error);
      if (error) run.console = console;
    }
    read_printed(run, run.console.empty() ? run.dir / "log.txt" : run.console);
    return;
  }
  fs::remove(console, error);  // the run's log.txt has it all
  std::map<std::string, int> seen;
  for (const auto& r : record->results) {
    RunResult result{r.name, scene::format_number(r.value), r.unit};
    const int count = ++seen[result.name];
    if (count > 1) result.name.append(1, '_').append(std::to_string(count));
    run.results.push_back(std::move(result));
  }
  run.particle_steps_per_s = record->particle_steps_per_s;
  run.timestep_fraction = record->timestep_fraction;
  if (run.exit_status != 0 && run.error.empty()) {
    const std::string& reason = record->reason;
    run.error = trim(reason.substr(0, reason.find('\n')));
    if (run.error.empty()) run.error = "exit status " + std::to_string(run.exit_status) + ", nothing printed";
  }
}

fs::path run_log_of(const ChildRun& run) { return run.console.empty() ? run.dir / "log.txt" : run.console; }

// ------------------------------------------------------------ child processes

std::string run_dir_name(int number, int runs) {
  const int width = std::max(3, static_cast<int>(std::to_string(runs).size()));
  std::string digits = std::to_string(number);
  return "run_" + std::string(static_cast<std::size_t>(std::max(0, width - static_cast<int>(digits.size()))), '0') +
         digits;
}

void run_children(const std::vector<ChildRun*>& runs, int jobs, const std::string& who,
                  const std::function<void(ChildRun&)>& on_finished) {
  jobs = std::max(1, jobs);
  auto finish = [&](ChildRun& run) {
    run.finished = true;
    read_run_log(run);
    on_finished(run);
  };
  std::error_code exe_error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", exe_error);
  std::size_t next = 0, running = 0;
  while (next < runs.size() || running > 0) {
    while (running < static_cast<std::size_t>(jobs) && next < runs.size()) {
      ChildRun& run = *runs[next++];
      std::vector<std::string> args{exe_error ? std::string("firn") : exe.string()};
      args.insert(args.end(), run.args.begin(), run.args.end());
      // A run again into its folder (a sweep or calibration rerun) replaces its earlier files.
      // (One that goes on from its checkpoint has --resume instead.)
      if (is_run(run) && std::find(args.begin(), args.end(), "--resume") == args.end()) args.push_back("--overwrite");
      std::string why;
      std::error_code dir_error;
      fs::create_directories(run.dir, dir_error);
      run.started = Clock::now();
      if (dir_error) why = "cannot create the folder '" + run.dir.string() + "': " + dir_error.message();
      else run.pid = spawn(args, output_file(run), why);
      if (run.pid < 0) {
        run.exit_status = 127;
        run.error = who + ": " + why;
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
      for (ChildRun* run : runs)
        if (run->pid > 0 && !run->finished) {
          run->exit_status = 127;
          run->error = who + ": lost the process: " + std::strerror(errno);
          finish(*run);
        }
      running = 0;
      continue;
    }
    const auto found =
        std::find_if(runs.begin(), runs.end(), [&](const ChildRun* r) { return r->pid == pid && !r->finished; });
    if (found == runs.end()) continue;
    --running;
    ChildRun& run = **found;
    run.wall_s = std::chrono::duration<double>(ended - run.started).count();
    if (WIFEXITED(status)) {
      run.exit_status = WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
      run.exit_status = 128 + WTERMSIG(status);
      run.error = "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + signal_name(WTERMSIG(status)) + ")";
    }
    finish(run);
  }
}

// ------------------------------------------------------------ the table

Table runs_table(const std::vector<std::string>& lead_header, const std::vector<const ChildRun*>& runs,
                 const std::function<std::vector<std::string>(const ChildRun&)>& lead_cells) {
  const std::vector<std::string> tail{"wall_time_s", "particle_steps_per_s", "timestep_fraction", "exit_status",
                                      "error"};
  std::set<std::string> taken(lead_header.begin(), lead_header.end());
  taken.insert(tail.begin(), tail.end());

  // A column per result name and unit, in the order the runs first report them.
  std::vector<std::pair<std::string, std::string>> result_keys;
  for (const ChildRun* run : runs) {
    if (!run->finished) continue;
    for (const auto& r : run->results)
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
  table.header = lead_header;
  table.header.insert(table.header.end(), result_heads.begin(), result_heads.end());
  table.header.insert(table.header.end(), tail.begin(), tail.end());
  for (const ChildRun* run : runs) {
    if (!run->finished) continue;
    std::vector<std::string> row = lead_cells(*run);
    for (const auto& key : result_keys) {
      const auto found = std::find_if(run->results.begin(), run->results.end(), [&](const RunResult& r) {
        return r.name == key.first && r.unit == key.second;
      });
      row.push_back(found == run->results.end() ? std::string() : found->value);
    }
    row.push_back(format_number("%.3f", run->wall_s));
    row.push_back(run->particle_steps_per_s ? format_number("%.4g", *run->particle_steps_per_s) : std::string());
    row.push_back(run->timestep_fraction ? format_number("%.4g", *run->timestep_fraction) : std::string());
    row.push_back(std::to_string(run->exit_status));
    row.push_back(run->error);
    table.rows.push_back(std::move(row));
  }
  return table;
}

std::string table_csv(const Table& table) {
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t k = 0; k < cells.size(); ++k) out << (k ? "," : "") << csv_field(cells[k]);
    out << "\n";
  };
  line(table.header);
  for (const auto& row : table.rows) line(row);
  return out.str();
}

std::string table_markdown(const Table& table) {
  std::ostringstream out;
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

std::string describe_results(const ChildRun& run) {
  std::string text;
  for (const auto& r : run.results)
    text += (text.empty() ? "" : ", ") + r.name + " = " + format_number("%.6g", std::strtod(r.value.c_str(), nullptr)) +
            (r.unit.empty() || r.unit == "-" ? "" : " " + r.unit);  // 6 digits here; the tables have them all
  return text;
}

std::string describe_outcome(const ChildRun& run) {
  const std::string wall = format_number("%.1f", run.wall_s);
  if (run.exit_status != 0)
    return " failed (exit status " + std::to_string(run.exit_status) + ") in " + wall + " s: " + run.error;
  const std::string results = describe_results(run);
  return " done in " + wall + " s" + (results.empty() ? "" : ": " + results);
}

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

}  // namespace firn::app
