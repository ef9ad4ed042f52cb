#pragma once
// What this build of the solver is: version and compiled-in options.
#include <string>

namespace firn {

struct BuildInfo {
  std::string version;
  bool openmp;
  int max_threads;
  std::string install_plugin_dir;  ///< where `cmake --install` puts plugins
  std::string compiler;
  std::string lane_loops;  ///< the version of the contact, bond and particle loops this CPU runs (firn/lanes.hpp)
};

BuildInfo build_info();

}  // namespace firn
