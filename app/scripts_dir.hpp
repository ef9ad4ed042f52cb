#pragma once
// Where the firn program finds the Python scripts it runs (scripts/plot_calibrate.py for `firn
// calibrate`, scripts/report.py for `firn report`).
#include <filesystem>
#include <string>

namespace firn::app {

/// The script `name` (e.g. "report.py"): in FIRN_SCRIPT_DIR when that is set, else in an installed
/// copy beside the program (BIN/../share/firn/scripts) when there is one, else in the source tree's
/// scripts/ the program was built from. The path is returned whether or not the file exists there.
std::filesystem::path firn_script(const std::string& name);

}  // namespace firn::app
