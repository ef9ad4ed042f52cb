#include "scripts_dir.hpp"

#include <cstdlib>
#include <system_error>

#ifndef FIRN_SCRIPT_DIR
#define FIRN_SCRIPT_DIR "scripts"
#endif

namespace fs = std::filesystem;

namespace firn::app {

fs::path firn_script(const std::string& name) {
  if (const char* env = std::getenv("FIRN_SCRIPT_DIR")) return fs::path(env) / name;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path installed = (exe.parent_path() / ".." / "share" / "firn" / "scripts" / name).lexically_normal();
    if (fs::is_regular_file(installed, error)) return installed;
  }
  return fs::path(FIRN_SCRIPT_DIR) / name;
}

}  // namespace firn::app
