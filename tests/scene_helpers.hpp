#pragma once
// Shared by the scene-layer tests: a temporary output folder, the test plugin
// registry, and a scene run with its printed text captured.
#include "scene/scene.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <string>

namespace firn_scene_test {

namespace fs = std::filesystem;
using firn::scene::SceneError;
using firn::scene::SceneOptions;
using firn::scene::SceneOutcome;

struct SceneTempDir {
  fs::path path;
  SceneTempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("firn_test_scene_" + std::to_string(rd()) + std::to_string(rd()));
  }
  ~SceneTempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

inline fs::path scene_file(const std::string& name) { return fs::path(FIRN_SOURCE_DIR) / "tests" / "scenes" / name; }

inline firn::PluginRegistry& test_plugins() {
  static firn::PluginRegistry registry({FIRN_TEST_PLUGIN_DIR});
  return registry;
}

/// Runs a scene with its output in `out_dir`, one thread (the test machines are
/// shared), and the printed text captured in `printed`/`progress`.
struct SceneRun {
  SceneOptions options;
  std::ostringstream printed, progress;

  SceneRun(const std::string& name, const fs::path& out_dir, std::map<std::string, std::string> sets = {},
           bool check_only = false) {
    options.path = scene_file(name);
    options.sets = std::move(sets);
    options.out_dir = out_dir;
    options.threads = 1;
    options.check_only = check_only;
    options.out = &printed;
    options.progress = &progress;
    options.warnings = &progress;  // in order with the progress lines, as on a terminal's stderr
  }
  SceneOutcome run() { return firn::scene::run_scene(options, test_plugins()); }
  std::string error() {
    try {
      run();
    } catch (const SceneError& e) {
      return e.what();
    }
    FAIL("scene " << options.path << " did not fail");
    return "";
  }
};

inline double result(const SceneOutcome& outcome, const std::string& name) {
  for (const auto& r : outcome.results)
    if (r.name == name) return r.value;
  FAIL("no result " << name);
  return 0;
}

}  // namespace firn_scene_test
