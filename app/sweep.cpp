// `firn sweep`: the grid and its table (docs/sweep.md); the child processes and reading back
// what each printed are child_runs.cpp's.
#include "sweep.hpp"

#include <firn/io.hpp>

#include <algorithm>
#include <iostream>
#include <ostream>
#include <sstream>

namespace fs = std::filesystem;

namespace firn::app {

namespace {

/// A run of the grid: its values, one per SweepParam.
struct Run : ChildRun {
  std::vector<std::string> values;
};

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
  out << table_markdown(table);
  return out.str();
}

std::string describe_values(const std::vector<SweepParam>& params, const Run& run) {
  std::string text;
  for (std::size_t k = 0; k < params.size(); ++k)
    if (params[k].swept()) text += (text.empty() ? "" : ", ") + params[k].key + "=" + run.values[k];
  return text.empty() ? "" : " (" + text + ")";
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
    run.args = {"run", options.scene.string()};
    for (std::size_t k = 0; k < options.params.size(); ++k)
      run.args.insert(run.args.end(), {"--set", options.params[k].key + "=" + run.values[k]});
    run.args.insert(run.args.end(), {"--out", run.dir.string(), "--threads", std::to_string(threads)});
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
    std::vector<std::string> lead{"run"};
    for (const auto& p : options.params)
      if (p.swept()) lead.push_back(p.key);
    std::vector<const ChildRun*> rows;
    for (const auto& run : runs) rows.push_back(&run);
    const Table table = runs_table(lead, rows, [&](const ChildRun& child) {
      const Run& run = static_cast<const Run&>(child);
      std::vector<std::string> cells{std::to_string(run.number)};
      for (std::size_t k = 0; k < options.params.size(); ++k)
        if (options.params[k].swept()) cells.push_back(run.values[k]);
      return cells;
    });
    try {
      io::write_file_atomically(dir / "sweep.csv", table_csv(table));
      io::write_file_atomically(dir / "sweep.md",
                                to_markdown(table, options, dir, static_cast<int>(total), passed, failed));
    } catch (const std::exception& e) {
      if (!table_failed) std::cerr << "firn: sweep: " << e.what() << std::endl;
      table_failed = true;
    }
  };
  write_tables();  // the header alone: an older table of this folder is not mistaken for this sweep's

  auto finish = [&](ChildRun& child) {
    const Run& run = static_cast<const Run&>(child);
    (run.exit_status == 0 ? passed : failed) += 1;
    write_tables();
    out << "sweep: run " << run.number << "/" << total << describe_values(options.params, run) << describe_outcome(run)
        << std::endl;
  };
  std::vector<ChildRun*> children;
  for (auto& run : runs) children.push_back(&run);
  run_children(children, jobs, "sweep", finish);

  out << "sweep: " << total << " run" << (total == 1 ? "" : "s") << ": " << passed << " passed, " << failed
      << " failed; table in " << (dir / "sweep.csv").string() << " and " << (dir / "sweep.md").string() << std::endl;
  for (const auto& run : runs)
    if (run.exit_status != 0) out << "sweep: run " << run.number << " failed: see " << run_log_of(run).string() << "\n";
  out << std::flush;
  return failed > 0 || table_failed ? 1 : 0;
}

}  // namespace firn::app
