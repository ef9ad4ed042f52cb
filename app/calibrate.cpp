// `firn calibrate` (calibrate.hpp, docs/calibrate.md): a `firn check` of the scene first (the
// parameter and the result exist), then Brent's method over points, each point K child runs
// (one per seed) started and read back by child_runs.cpp. Every finished run leaves a record
// (run_NNN/calibrate_run.txt) so that a rerun into the same folder reuses it.
#include "calibrate.hpp"

#include "child_runs.hpp"
#include "scene/checkpoint.hpp"
#include "scene/scene.hpp"
#include "scene/schema.hpp"  // format_number: the shortest text that reads back the same
#include "root_finder.hpp"
#include "scripts_dir.hpp"

#include <firn/io.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include <sys/wait.h>

namespace fs = std::filesystem;

namespace firn::app {

namespace {

constexpr const char* record_name = "calibrate_run.txt";

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

std::string g6(double x) { return format_number("%.6g", x); }

/// Half a unit in the last digit of x printed with %.6g, as firn.result prints.
double print_resolution(double x) {
  if (x == 0 || !std::isfinite(x)) return 0.0;
  return 0.5 * std::pow(10.0, std::floor(std::log10(std::abs(x))) - 5);
}
std::string g3(double x) { return format_number("%.3g", x); }

/// A run failed, or did not report the result as a number: exit status 1.
class RunFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CalRun : ChildRun {
  int point = 0;
  std::string x_text;
  int seed = 0;  ///< 0: none set
  bool reused = false;
  std::vector<std::string> key;  ///< the arguments that identify it: run SCENE --set ...
};

struct Point {
  int number = 0;
  double x = 0.0;
  std::string x_text;
  std::vector<CalRun*> runs;
  std::vector<double> values;  ///< the target result of each run
  double mean = 0.0;
  double se = 0.0;  ///< standard error of the mean; 0 with one run
  double sigma = 0.0;  ///< se with the print resolution: what the root finder gets
};

/// How a run's record names its scene: the absolute, normalised path.
std::string scene_key(const fs::path& scene) { return fs::weakly_canonical(fs::absolute(scene)).lexically_normal().string(); }
/// A scene recorded by a relative path that does not resolve from here: its file name only.
std::string moved_scene_key(const fs::path& scene) { return "(moved) " + scene.filename().string(); }

/// A finished run found in the folder.
struct Record {
  int number = 0;
  int exit_status = -1;
  double wall_s = 0.0;
};

/// The run folders of `dir` (run_NNN), by their record's key; `taken` gets every number that
/// has a record (a finished run, or one started whose calibration was stopped: exit status -1;
/// not overwritten unless the same run is run again).
std::map<std::vector<std::string>, Record> read_records(const fs::path& dir, std::set<int>& taken) {
  std::map<std::vector<std::string>, Record> records;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.size() < 5 || name.compare(0, 4, "run_") != 0 ||
        name.find_first_not_of("0123456789", 4) != std::string::npos)
      continue;
    std::ifstream in(entry.path() / record_name);
    if (!in) continue;
    Record record;
    bool has_status = false;
    record.number = std::atoi(name.c_str() + 4);
    std::vector<std::string> key;
    std::string line;
    while (std::getline(in, line)) {
      if (line.compare(0, 4, "arg ") == 0) key.push_back(line.substr(4));
      else if (line.compare(0, 12, "exit_status ") == 0) record.exit_status = std::atoi(line.c_str() + 12), has_status = true;
      else if (line.compare(0, 12, "wall_time_s ") == 0) record.wall_s = std::atof(line.c_str() + 12);
    }
    if (key.empty() || !has_status) continue;
    taken.insert(record.number);
    if (key.size() > 1) {
      // The scene as an absolute path, so that a calibration resumed from another folder finds
      // its runs; a scene recorded relative to a folder not known here (an older record) is
      // matched by its file name.
      const fs::path scene = key[1];
      key[1] = scene.is_absolute() || fs::exists(scene) ? scene_key(scene) : moved_scene_key(scene);
    }
    const auto found = records.find(key);
    // The same run twice (copied folders): the passed one, then the lower number.
    if (found == records.end() || (found->second.exit_status != 0 && record.exit_status == 0) ||
        (found->second.exit_status == record.exit_status && record.number < found->second.number))
      records[key] = record;
  }
  return records;
}

/// Whether run.dir holds the checkpoint of this very run, from this folder (firn run --resume
/// would take it): the same scene, --set values, --out and working folder.
bool resumable(const CalRun& run) {
  const auto header = scene::checkpoint_header(run.dir / scene::checkpoint_file_name);
  if (!header || header->scene != run.key[1] || header->out_dir != run.dir.string()) return false;
  std::error_code error;
  if (header->dir != fs::current_path(error).string()) return false;
  std::map<std::string, std::string> sets;
  for (std::size_t k = 2; k + 1 < run.key.size(); k += 2) {
    if (run.key[k] != "--set") return false;
    const std::string& kv = run.key[k + 1];
    const auto eq = kv.find('=');
    if (eq == std::string::npos) return false;
    sets[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return sets == header->sets;
}

void write_record(const CalRun& run) {
  std::ostringstream text;
  text << "# firn calibrate: the run in this folder; a calibration into the same folder reuses it when it passed\n";
  for (const auto& arg : run.key) text << "arg " << arg << "\n";
  text << "exit_status " << run.exit_status << "\n" << "wall_time_s " << format_number("%.3f", run.wall_s) << "\n";
  io::write_file_atomically(run.dir / record_name, text.str());
}

const char* stop_name(RootStop stop) {
  switch (stop) {
    case RootStop::tolerance: return "tolerance";
    case RootStop::scatter: return "scatter";
    case RootStop::bracket_scatter: return "bracket_scatter";
    case RootStop::bracket_width: return "bracket_width";
    case RootStop::not_bracketed: return "not_bracketed";
    case RootStop::not_monotone: return "not_monotone";
    case RootStop::max_evaluations: return "max_points";
  }
  return "?";
}

/// Where scripts/plot_calibrate.py is: FIRN_SCRIPT_DIR, then an installed copy beside the program
/// (BIN/../share/firn/scripts), then the source tree (scripts_dir.hpp).
fs::path plot_script() { return firn_script("plot_calibrate.py"); }

std::string shell_quote(const std::string& s) {
  std::string quoted = "'";
  for (const char c : s) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace

// ------------------------------------------------------------ parsing

CalibrateTarget parse_calibrate_target(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw CalibrateUsageError("expects RESULT=VALUE[UNIT], got '" + text + "' (no '=')");
  CalibrateTarget target;
  target.result = trim(text.substr(0, eq));
  if (target.result.empty()) throw CalibrateUsageError("expects RESULT=VALUE[UNIT], got '" + text + "' (no result name)");
  target.text = trim(text.substr(eq + 1));
  const char* begin = target.text.c_str();
  char* end = nullptr;
  target.value = std::strtod(begin, &end);
  if (end == begin)
    throw CalibrateUsageError("expects RESULT=VALUE[UNIT], got '" + text + "' (no number after '=')");
  if (!std::isfinite(target.value))
    throw CalibrateUsageError("the target value in '" + text + "' is not a finite number");
  target.unit = trim(std::string(end));
  return target;
}

std::pair<double, double> parse_calibrate_range(const std::string& text) {
  const auto comma = text.find(',');
  auto number = [&](const std::string& part) {
    const std::string t = trim(part);
    const char* begin = t.c_str();
    char* end = nullptr;
    const double x = std::strtod(begin, &end);
    if (t.empty() || end == begin || *end != '\0' || !std::isfinite(x))
      throw CalibrateUsageError("expects LO,HI (two numbers), got '" + text + "' ('" + t + "' is not a number)");
    return x;
  };
  if (comma == std::string::npos) throw CalibrateUsageError("expects LO,HI (two numbers), got '" + text + "'");
  const double lo = number(text.substr(0, comma)), hi = number(text.substr(comma + 1));
  if (!(lo < hi)) throw CalibrateUsageError("expects LO < HI, got '" + text + "'");
  return {lo, hi};
}

bool same_unit(const std::string& given, const std::string& printed) {
  auto plain = [](std::string u) {
    u.erase(std::remove_if(u.begin(), u.end(), [](char c) { return c == '^' || c == ' '; }), u.end());
    return u;
  };
  return given.empty() || given == printed || plain(given) == plain(printed);
}

fs::path default_calibrate_dir(const fs::path& scene) {
  return fs::path("out") / ("calibrate_" + scene.stem().string());
}

// ------------------------------------------------------------ the calibration

int run_calibrate(const CalibrateOptions& o, std::ostream& out) {
  const fs::path dir = o.out_dir.empty() ? default_calibrate_dir(o.scene) : o.out_dir;
  const int jobs = std::max(1, o.jobs);
  const int threads = o.threads > 0 ? o.threads : default_threads_per_run(jobs);
  const double tolerance = o.tolerance >= 0 ? o.tolerance : 1e-3 * std::abs(o.target.value);
  const std::string& name = o.target.result;
  auto fail = [&](const std::string& message, int status) {
    out << std::flush;
    std::cerr << "firn: calibrate: " << message << std::endl;
    return status;
  };
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) return fail("cannot create the folder '" + dir.string() + "': " + error.message(), 1);

  const int seeds = std::max(0, o.seeds);
  std::vector<int> seed_list;
  for (int k = 1; k <= seeds; ++k) seed_list.push_back(k);
  if (seed_list.empty()) seed_list.push_back(0);
  std::vector<std::string> fixed_args;
  for (const auto& [key, value] : o.sets) fixed_args.insert(fixed_args.end(), {"--set", key + "=" + value});

  out << "calibrate: " << o.param << " in [" << scene::format_number(o.lo) << ", " << scene::format_number(o.hi) << "] for "
      << name << " = " << g6(o.target.value) << (o.target.unit.empty() ? "" : " " + o.target.unit) << " in "
      << o.scene.string() << ", "
      << (seeds > 0 ? std::to_string(seeds) + " seed" + (seeds == 1 ? "" : "s") + " (" + o.seed_param + " = 1.." +
                          std::to_string(seeds) + ") a point"
                    : std::string("one run a point (the scene's own seed)"))
      << ", " << jobs << " at a time, " << threads << " thread" << (threads == 1 ? "" : "s") << " each, into "
      << dir.string() << std::endl;

  // 1. `firn check`: the parameter, the seed parameter and the result exist, before any run.
  {
    ChildRun check;
    check.dir = dir / "check";
    check.args = {"check", o.scene.string(), "--set", o.param + "=" + scene::format_number(o.lo)};
    if (seeds > 0) check.args.insert(check.args.end(), {"--set", o.seed_param + "=1"});
    check.args.insert(check.args.end(), fixed_args.begin(), fixed_args.end());
    run_children({&check}, 1, "calibrate", [](ChildRun&) {});
    if (check.exit_status != 0) {
      const bool undeclared = check.error.find("no firn.params call declares") != std::string::npos;
      return fail((undeclared ? "the scene has no such parameter: " : "the check of the scene failed: ") + check.error +
                      " (see " + (check.dir / "log.txt").string() + ")",
                  undeclared || check.exit_status == 2 ? 2 : 1);
    }
    if (std::find(check.check_results.begin(), check.check_results.end(), name) == check.check_results.end()) {
      std::string list;
      for (const auto& r : check.check_results) list += (list.empty() ? "" : ", ") + r;
      return fail(o.scene.string() + " reports no result '" + name + "'; it reports: " + (list.empty() ? "none" : list),
                  2);
    }
  }

  // 2. The runs: those in the folder already are reused.
  std::set<int> taken;
  const auto records = read_records(dir, taken);
  std::deque<CalRun> runs;
  std::vector<Point> points;
  int next_free = 1, reused_count = 0, new_count = 0;
  std::string result_unit;
  bool unit_known = false;
  auto allocate = [&] {
    while (taken.count(next_free)) ++next_free;
    taken.insert(next_free);
    return next_free;
  };
  auto describe = [&](const CalRun& run) {
    return " (" + o.param + "=" + run.x_text + (run.seed > 0 ? ", " + o.seed_param + "=" + std::to_string(run.seed) : "") +
           ")";
  };
  auto with_unit = [&](const std::string& value) {
    return value + (result_unit.empty() || result_unit == "-" ? "" : " " + result_unit);
  };
  auto value_text = [&](const Point& p) {
    return with_unit(g6(p.mean) + (p.values.size() > 1 ? " +- " + g3(p.se) : ""));
  };
  auto point_text = [&](const Point& p) {
    return o.param + " = " + g6(p.x) + ": " + name + " = " + value_text(p) +
           (p.values.size() > 1 ? " (mean of " + std::to_string(p.values.size()) + " seeds +- its standard error)" : "");
  };

  // The tables, rewritten after each run.
  std::string outcome = "Running.";
  bool table_failed = false;
  auto write_tables = [&] {
    std::vector<std::string> lead{"run", "point", o.param};
    if (seeds > 0) lead.push_back(o.seed_param);
    lead.push_back("reused");
    std::vector<const ChildRun*> rows;
    for (const auto& run : runs) rows.push_back(&run);
    const Table table = runs_table(lead, rows, [&](const ChildRun& child) {
      const CalRun& run = static_cast<const CalRun&>(child);
      std::vector<std::string> cells{std::to_string(run.number), std::to_string(run.point), run.x_text};
      if (seeds > 0) cells.push_back(std::to_string(run.seed));
      cells.push_back(run.reused ? "yes" : "no");
      return cells;
    });
    const std::string suffix = scene::unit_suffix(result_unit);
    const std::string column = suffix.empty() ? name : name + "_" + suffix;
    Table point_table;
    point_table.header = {"point", o.param, column, suffix.empty() ? "standard_error" : "standard_error_" + suffix,
                          "seeds"};
    for (const auto& p : points)
      if (!p.values.empty() && p.values.size() == p.runs.size())  // its runs all read
        point_table.rows.push_back({std::to_string(p.number), p.x_text, g6(p.mean), g6(p.se), std::to_string(p.values.size())});
    std::ostringstream md;
    md << "# Calibration of " << o.param << " in " << o.scene.filename().string() << "\n\n";
    if (!o.command_line.empty()) md << "`" << o.command_line << "`\n\n";
    md << "Target: " << name << " = " << o.target.text << ". " << outcome << "\n\n"
       << "## Points\n\nEach point is the mean of its runs"
       << (seeds > 1 ? " (one per seed), +- the standard error of that mean" : "") << ".\n\n"
       << table_markdown(point_table) << "\n## Runs\n\nEach run's output and log are in `"
       << (dir / "run_NNN").string() << "/` (`log.txt`).\n\n"
       << table_markdown(table);
    try {
      io::write_file_atomically(dir / "calibrate.csv", table_csv(table));
      io::write_file_atomically(dir / "calibrate_points.csv", table_csv(point_table));
      io::write_file_atomically(dir / "calibrate.md", md.str());
    } catch (const std::exception& e) {
      if (!table_failed) std::cerr << "firn: calibrate: " << e.what() << std::endl;
      table_failed = true;
    }
  };
  write_tables();

  // One call of the root finder: the points at xs, all their runs at once.
  auto evaluate = [&](const std::vector<double>& xs) {
    const std::size_t first_point = points.size();
    std::vector<ChildRun*> fresh;
    for (const double x : xs) {
      Point p;
      p.number = static_cast<int>(points.size()) + 1;
      p.x = x;
      p.x_text = scene::format_number(x);
      for (const int seed : seed_list) {
        CalRun& run = runs.emplace_back();
        run.point = p.number;
        run.x_text = p.x_text;
        run.seed = seed;
        run.key = {"run", scene_key(o.scene), "--set", o.param + "=" + p.x_text};
        if (seed > 0) run.key.insert(run.key.end(), {"--set", o.seed_param + "=" + std::to_string(seed)});
        run.key.insert(run.key.end(), fixed_args.begin(), fixed_args.end());
        auto record = records.find(run.key);
        if (record == records.end()) {
          auto by_name = run.key;
          by_name[1] = moved_scene_key(o.scene);
          record = records.find(by_name);
        }
        if (record != records.end() && record->second.exit_status == 0) {
          run.number = record->second.number;
          run.dir = dir / run_dir_name(run.number, run.number);
          run.reused = run.finished = true;
          run.wall_s = record->second.wall_s;
          read_run_log(run);
          ++reused_count;
          out << "calibrate: run " << run.number << describe(run) << " reused: " << describe_results(run) << std::endl;
        } else {
          run.number = record != records.end() ? record->second.number : allocate();
          run.dir = dir / run_dir_name(run.number, run.number);
          run.args = run.key;
          run.args.insert(run.args.end(), {"--out", run.dir.string(), "--threads", std::to_string(threads)});
          // A run the calibration started before it was stopped goes on from its checkpoint.
          if (record != records.end() && resumable(run)) {
            run.args.insert(run.args.end(), {"--resume", run.dir.string()});
            out << "calibrate: run " << run.number << describe(run) << " goes on from its checkpoint" << std::endl;
          }
          const int status = run.exit_status;
          run.exit_status = -1;  // started: a calibration stopped now resumes it
          std::error_code made;
          fs::create_directories(run.dir, made);  // (a folder that cannot be made fails the run below)
          if (!made) write_record(run);
          run.exit_status = status;
          fresh.push_back(&run);
          ++new_count;
        }
        p.runs.push_back(&run);
      }
      points.push_back(std::move(p));
    }
    run_children(fresh, jobs, "calibrate", [&](ChildRun& child) {
      CalRun& run = static_cast<CalRun&>(child);
      try {
        write_record(run);
      } catch (const std::exception& e) {
        std::cerr << "firn: calibrate: " << e.what() << std::endl;
      }
      write_tables();
      out << "calibrate: run " << run.number << describe(run) << describe_outcome(run) << std::endl;
    });
    for (std::size_t k = first_point; k < points.size(); ++k)
      for (const CalRun* run : points[k].runs)
        if (run->exit_status != 0)
          throw RunFailure("run " + std::to_string(run->number) + describe(*run) + " failed (exit status " +
                           std::to_string(run->exit_status) + "): " + run->error + "; see " +
                           run_log_of(*run).string());

    std::vector<RootValue> values;
    for (std::size_t k = first_point; k < points.size(); ++k) {
      Point& p = points[k];
      for (const CalRun* run : p.runs) {
        const auto found = std::find_if(run->results.begin(), run->results.end(),
                                        [&](const RunResult& r) { return r.name == name; });
        if (found == run->results.end()) {
          std::string list;
          for (const auto& r : run->results) list += (list.empty() ? "" : ", ") + r.name;
          throw RunFailure("run " + std::to_string(run->number) + describe(*run) + " did not report '" + name +
                           "' (it reported: " + (list.empty() ? "nothing" : list) + "); see " +
                           run_log_of(*run).string());
        }
        if (!unit_known) {
          result_unit = found->unit;
          unit_known = true;
          if (!same_unit(o.target.unit, result_unit))
            throw CalibrateUsageError("the scene prints " + name + " in " +
                                      (result_unit.empty() || result_unit == "-" ? "no unit ('" + result_unit + "')"
                                                                                  : result_unit) +
                                      ", the target " + o.target.text + " is in " + o.target.unit +
                                      ": give it in " + (result_unit == "-" ? "no unit" : result_unit) +
                                      " or without a unit");
        }
        char* end = nullptr;
        const double value = std::strtod(found->value.c_str(), &end);
        if (end == found->value.c_str() || !std::isfinite(value))
          throw RunFailure("run " + std::to_string(run->number) + describe(*run) + " reported " + name + " = " +
                           found->value + ", not a finite number; see " + run_log_of(*run).string());
        p.values.push_back(value);
      }
      const double n = static_cast<double>(p.values.size());
      double sum = 0;
      for (const double v : p.values) sum += v;
      p.mean = sum / n;
      double ss = 0;
      for (const double v : p.values) ss += (v - p.mean) * (v - p.mean);
      p.se = n > 1 ? std::sqrt(ss / (n - 1) / n) : 0.0;
      // The runs print 6 significant digits: half the last one is known no better, and adds to the scatter.
      p.sigma = std::hypot(p.se, print_resolution(p.mean));
      values.push_back({p.mean - o.target.value, p.sigma});
      out << "calibrate: point " << p.number << ": " << point_text(p) << std::endl;
    }
    write_tables();
    return values;
  };

  RootOptions root_options;
  root_options.f_tolerance = tolerance;
  root_options.x_tolerance = 1e-9 * (o.hi - o.lo);
  root_options.max_evaluations = o.max_points;
  const auto started = std::chrono::steady_clock::now();
  RootResult root;
  int status = 0;
  std::string message;
  try {
    root = find_root(o.lo, o.hi, evaluate, root_options);
  } catch (const CalibrateUsageError& e) {
    outcome = std::string("Stopped: ") + e.what() + ".";
    write_tables();
    return fail(e.what(), 2);
  } catch (const RunFailure& e) {
    outcome = std::string("Stopped: ") + e.what() + ".";
    write_tables();
    return fail(e.what(), 1);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  const auto at = [&](double x) -> const Point& {
    return *std::find_if(points.begin(), points.end(), [&](const Point& p) { return p.x == x; });
  };
  const Point& best = at(root.best.x);
  const Point& other = at(root.other.x);
  const std::string target_text = name + " = " + with_unit(g6(o.target.value));
  const double bracket_lo = std::min(root.best.x, root.other.x), bracket_hi = std::max(root.best.x, root.other.x);
  const std::string bracket = "[" + scene::format_number(bracket_lo) + ", " + scene::format_number(bracket_hi) + "]";
  std::string summary;
  if (root_found(root.stop)) {
    std::string why;
    switch (root.stop) {
      case RootStop::tolerance:
        why = "the result is within the tolerance: |" + g6(best.mean) + " - " + g6(o.target.value) + "| = " +
              g3(std::abs(best.mean - o.target.value)) + " <= " + with_unit(g3(tolerance));
        break;
      case RootStop::scatter:
        why = "the target is within the scatter: |" + g6(best.mean) + " - " + g6(o.target.value) + "| <= " +
              with_unit(g3(best.sigma)) + " (" + (best.values.size() > 1 ? "the standard error of the mean and " : "") +
              "the printed digits)";
        break;
      case RootStop::bracket_scatter:
        why = "the bracket " + bracket + " is inside the scatter: its ends' means differ by " +
              g3(std::abs(best.mean - other.mean)) + " <= their standard errors together " +
              with_unit(g3(best.sigma + other.sigma));
        break;
      default: why = "the bracket " + bracket + " is narrower than the x tolerance"; break;
    }
    summary = o.param + " = " + g6(best.x) + " +- " + g3(root.uncertainty) + " (scatter +- " +
              g3(root.x_sigma) + ", search +- " + g3(root.x_search) + ", local slope " + g3(root.slope) + " " +
              (result_unit == "-" ? "" : result_unit + " ") + "per unit of " + o.param + ")";
    out << "calibrate: found " << summary << "; " << name << " = " << value_text(best) << " at " << o.param << " = " << g6(best.x)
        << " against the target " << with_unit(g6(o.target.value)) << "; stopped: " << why << std::endl;
    outcome = "Found " + summary + ": " + name + " = " + value_text(best) + " at " + o.param + " = " +
              best.x_text + " (point " + std::to_string(best.number) + "). Stopped because " + why + ".";
  } else if (root.stop == RootStop::not_bracketed) {
    const Point& lo = at(o.lo);
    const Point& hi = at(o.hi);
    message = "the target " + target_text + " is outside what " + o.param + " in [" + scene::format_number(o.lo) + ", " +
              scene::format_number(o.hi) + "] reaches: " + name + " is " + value_text(lo) + " at " + o.param +
              " = " + lo.x_text + " and " + value_text(hi) + " at " + o.param + " = " + hi.x_text +
              "; widen --range or change the target";
    status = 1;
  } else if (root.stop == RootStop::not_monotone) {
    const Point& a = at(root.violation_left.x);
    const Point& b = at(root.violation_right.x);
    message = name + " is not monotone in " + o.param + " over [" + scene::format_number(o.lo) + ", " +
              scene::format_number(o.hi) + "]: " + value_text(a) + " at " + o.param + " = " + g6(a.x) + " but " +
              value_text(b) + " at " + o.param + " = " + g6(b.x) + " (the ends give " + value_text(at(o.lo)) +
              " and " + value_text(at(o.hi)) + (seeds > 1 ? "; further apart than the standard errors allow" : "") +
              "); narrow --range to a part where it is monotone";
    status = 1;
  } else {
    message = "no convergence in " + std::to_string(points.size()) + " points (--max-points " +
              std::to_string(o.max_points) + "): the bracket is " + bracket + ", the best point " + point_text(best);
    status = 1;
  }
  if (status != 0) outcome = "No root: " + message + ".";
  write_tables();

  // The one-line result, for scripts and the plot.
  {
    Table result;
    result.header = {"parameter", "value", "uncertainty", "scatter_uncertainty", "search_uncertainty", "bracket_low",
                     "bracket_high", "slope", "result", "unit", "target", "mean_at_value", "standard_error_at_value",
                     "stop", "points", "runs", "exit_status"};
    const bool found = root_found(root.stop);
    result.rows.push_back({o.param, found ? best.x_text : "", found ? g6(root.uncertainty) : "",
                           found ? g6(root.x_sigma) : "", found ? g6(root.x_search) : "", scene::format_number(bracket_lo),
                           scene::format_number(bracket_hi), found ? g6(root.slope) : "", name, result_unit,
                           g6(o.target.value), g6(best.mean), g6(best.se), stop_name(root.stop),
                           std::to_string(points.size()), std::to_string(runs.size()), std::to_string(status)});
    try {
      io::write_file_atomically(dir / "calibrate_result.csv", table_csv(result));
    } catch (const std::exception& e) {
      std::cerr << "firn: calibrate: " << e.what() << std::endl;
      table_failed = true;
    }
  }

  out << "calibrate: " << points.size() << " point" << (points.size() == 1 ? "" : "s") << ", " << runs.size()
      << " run" << (runs.size() == 1 ? "" : "s") << " (" << new_count << " new, " << reused_count
      << " reused from an earlier calibration) in " << format_number("%.1f", wall) << " s; tables in "
      << (dir / "calibrate.csv").string() << ", " << (dir / "calibrate_points.csv").string() << " and "
      << (dir / "calibrate.md").string() << std::endl;

  if (o.plot) {
    // Debian's python3 first: python3-matplotlib installs there, whatever python3 is first on PATH.
    const fs::path script = plot_script();
    int code = 127;
    for (const char* python : {"/usr/bin/python3", "python3"}) {
      if (python[0] == '/' && !fs::exists(python, error)) continue;
      const std::string command = std::string(python) + " " + shell_quote(script.string()) + " " +
                                  shell_quote(dir.string()) + " > " + shell_quote((dir / "plot_log.txt").string()) +
                                  " 2>&1";
      out << std::flush;
      const int rc = std::system(command.c_str());
      code = rc != -1 && WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
      if (code != 3 && code != 127) break;  // 3: that python3 has no matplotlib
    }
    if (code == 0) out << "calibrate: plot " << (dir / "calibrate.png").string() << std::endl;
    else if (code == 3) out << "calibrate: no plot: python3 has no matplotlib (install python3-matplotlib)" << std::endl;
    else if (code == 127) out << "calibrate: no plot: python3 was not found" << std::endl;
    else
      out << "calibrate: no plot: " << script.string() << " failed (see " << (dir / "plot_log.txt").string() << ")"
          << std::endl;
  }
  out << std::flush;
  if (status != 0) return fail(message, status);
  return table_failed ? 1 : 0;
}

}  // namespace firn::app
