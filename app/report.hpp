#pragma once
// `firn report OUT` and `firn run ... --report` (docs/output.md, "The report"): scripts/report.py
// writes OUT/report.html, a page of the run's results against the paper, plots of its records,
// its last frame and its parameters.
#include <filesystem>
#include <ostream>

namespace firn::app {

/// Runs scripts/report.py (where firn_script finds it) on the run folder `dir`, with Debian's
/// /usr/bin/python3 first (python3-matplotlib installs there), then the python3 on PATH; with
/// `render` false, without the last frame (--no-render). What the script prints goes to the
/// terminal. Returns its exit status: 0 written, 1 no run.json in `dir` (the script says so,
/// naming the folder), ...; or 1, with a message on `err`, when the script, python3 or
/// matplotlib is missing; 128 + N when the script was killed by signal N.
int write_report(const std::filesystem::path& dir, bool render, std::ostream& err);

/// `firn run --report`: write_report on the run's folder after the run, whatever its status; a
/// report that fails only warns on `err` (the run's exit status stays its own).
void report_after_run(const std::filesystem::path& dir, std::ostream& err);

}  // namespace firn::app
