#include <firn/build_info.hpp>
#include <firn/lanes.hpp>

#ifdef FIRN_WITH_OPENMP
#include <omp.h>
#endif

namespace firn {

BuildInfo build_info() {
  BuildInfo b;
  b.version = FIRN_VERSION;
#ifdef FIRN_WITH_OPENMP
  b.openmp = true;
  b.max_threads = omp_get_max_threads();
#else
  b.openmp = false;
  b.max_threads = 1;
#endif
  b.install_plugin_dir = FIRN_INSTALL_PLUGIN_DIR;
  b.compiler = std::string("g++ ") + __VERSION__;
  b.lane_loops = lane_code_name(lane_code());
  return b;
}

}  // namespace firn
