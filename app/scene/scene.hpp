#pragma once
// The scene layer: runs a Lua 5.4 scene script that builds and steps a
// firn::Simulation through the `firn` table (see schema.cpp for every function).
#include <firn/plugin.hpp>
#include <firn/types.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace firn::scene {

struct SceneOptions {
  std::filesystem::path path;                 ///< the scene script
  std::map<std::string, std::string> sets;    ///< --set key=value overrides of firn.params
  std::filesystem::path out_dir;              ///< --out: replaces every output dir of the scene; empty keeps them
  int threads = 0;                            ///< 0 leaves OpenMP's default
  bool check_only = false;                    ///< sim:run reports what it would do instead of stepping
  std::ostream* out = nullptr;                ///< results and the check report; nullptr: std::cout
  std::ostream* progress = nullptr;           ///< progress lines; nullptr: std::cerr
  double checkpoint_minutes = 10.0;           ///< wall-clock minutes between checkpoints inside sim:run; 0: none
  std::filesystem::path resume;               ///< a checkpoint (file, or the folder holding checkpoint.firn) to continue
  const std::atomic<bool>* interrupt = nullptr;  ///< when it turns true (SIGINT): write a checkpoint and stop
};

/// One `firn.result(name, value, unit, paper)` of the scene.
struct SceneResult {
  std::string name;
  double value = 0.0;
  std::string unit;
  std::string paper;
};

struct SceneOutcome {
  std::vector<SceneResult> results;
  std::vector<std::filesystem::path> output_dirs;  ///< where output or records were written
  std::int64_t steps = 0;                          ///< steps taken by all runs (0 in check mode)
};

/// The scene failed: a Lua error, a bad argument, a refused time step... The
/// message names the file and line where it could be located.
class SceneError : public Error {
 public:
  using Error::Error;
};

/// The run stopped on request (SIGINT, SIGTERM): after writing a checkpoint (the message says how to
/// continue), or in the scene's Lua code (the message says where).
class Interrupted : public SceneError {
 public:
  using SceneError::SceneError;
};

/// For a signal handler (async-signal-safe): makes the Lua code of the running scene, if
/// any, stop at its next instruction when it is outside sim:run, or when a callback has not
/// returned within lua_interrupt_grace instructions, with an Interrupted naming where. Call it
/// after setting SceneOptions::interrupt.
void interrupt_scene_lua() noexcept;
/// Lua instructions a callback or record column may still run after an interrupt before it
/// is stopped; the chunk's end, where the checkpoint is written, normally comes first.
constexpr int lua_interrupt_grace = 100'000'000;

/// Runs (or checks) a scene. Throws SceneError.
SceneOutcome run_scene(const SceneOptions& options, PluginRegistry& plugins);

}  // namespace firn::scene
