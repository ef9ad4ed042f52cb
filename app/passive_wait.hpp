#pragma once
// OpenMP threads that spin at barriers starve each other (and everything else)
// on a machine whose cores are shared: measured on a loaded 2-core machine, 2
// threads ran 0.4x the speed of 1 with spinning and 1.3x with passive waiting.
// libgomp reads OMP_WAIT_POLICY once, before main, so when the user has not set
// it the program sets it to passive and starts itself again.
#include <unistd.h>

#include <cstdlib>

namespace firn::app {

inline void prefer_passive_openmp_wait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  ::setenv("OMP_WAIT_POLICY", "passive", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: then run on with the default policy
}

}  // namespace firn::app
