#pragma once
// The scene layer: runs a Lua 5.4 scene script that builds and steps a
// firn::Simulation through the `firn` table (see schema.cpp for every function).
#include <firn/communicator.hpp>
#include <firn/plugin.hpp>
#include <firn/types.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace firn::scene {

struct SceneOutcome;

struct SceneOptions {
  std::filesystem::path path;                 ///< the scene script
  std::map<std::string, std::string> sets;    ///< --set key=value overrides of firn.params
  std::filesystem::path out_dir;              ///< --out: replaces every output dir of the scene; empty keeps them
  int threads = 0;                            ///< 0 leaves OpenMP's default
  bool check_only = false;                    ///< sim:run reports what it would do instead of stepping
  /// Run the scene's Lua restricted (scene/sandbox.hpp), as check_only always does: no os.execute,
  /// io.popen, package.loadlib or debug; Lua's files only below the scene's and the output folder.
  bool sandbox = false;
  /// Run values beyond a key's physical bounds (KeySpec::physical) with a warning instead of refusing them.
  bool force = false;
  std::ostream* out = nullptr;                ///< results and the check report; nullptr: std::cout
  std::ostream* progress = nullptr;           ///< progress lines; nullptr: std::cerr
  std::ostream* info = nullptr;               ///< the set-up's report (pack:, bond:, tool lines); nullptr: out
  std::ostream* warnings = nullptr;           ///< warnings; nullptr: std::cerr
  bool verbose = false;                       ///< also a line at each sim:run (what it runs)
  double checkpoint_minutes = 10.0;           ///< wall-clock minutes between checkpoints inside sim:run; 0: none
  std::filesystem::path resume;               ///< a checkpoint (file, or the folder holding checkpoint.firn) to continue
  const std::atomic<bool>* interrupt = nullptr;  ///< when it turns true (SIGINT): write a checkpoint and stop
  /// The signal that interrupted (0: none); over MPI ranks set on the ranks that did not get it.
  std::atomic<int>* interrupt_signal = nullptr;
  SceneOutcome* live = nullptr;  ///< when set, filled as the scene runs: a failed run's record keeps what it reached
  /// mpirun: the ranks every firn.simulation is split over (nullptr: one process). The script runs
  /// on every rank; only rank 0 writes the records and the .pvd, each rank its piece of a frame.
  std::shared_ptr<Communicator> communicator;
};

/// One `firn.result(name, value, unit, paper)` of the scene.
struct SceneResult {
  std::string name;
  double value = 0.0;
  std::string unit;
  std::string paper;
  bool nan_expected = false;  ///< the scene says a NaN is this result's right value
};

/// One firn.params parameter: the value the scene ran with, and whether --set gave it.
struct SceneParam {
  std::string name;
  std::string type;  ///< "number", "integer", "string" or "boolean"
  std::string value, default_value;  ///< as text; numbers in the shortest form that reads back the same
  bool from_set = false;
};

struct SceneOutcome {
  std::vector<SceneResult> results;
  std::vector<SceneParam> params;                  ///< in the order firn.params declared them
  std::vector<std::filesystem::path> output_dirs;  ///< where output or records were written
  std::int64_t steps = 0;                          ///< steps taken by all runs (0 in check mode)
  double particle_steps = 0.0;                     ///< particle-steps of the steps this process took
  double stepping_seconds = 0.0;                   ///< wall time inside those steps
  double timestep_fraction = 0.0;                  ///< time step / critical step, the largest of the simulations; 0: none ran
  bool blew_up = false;                            ///< the watchdog stopped a run (the error says where)
};

/// The scene failed: a Lua error, a bad argument, a refused time step... The
/// message names the file and line where it could be located.
class SceneError : public Error {
 public:
  using Error::Error;
};

/// The command line asked for what the scene does not have: a --set key no firn.params
/// declares. Bad usage (exit status 2); found before the scene's set-up where it can be.
class BadUsage : public SceneError {
 public:
  using SceneError::SceneError;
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
/// A unit as part of a name (docs/scenes.md, "Column names"): kPa -> kPa, kg/m^3 -> kg_per_m3,
/// m/s -> m_per_s, N m -> N_m, % -> percent; "-" and "" (dimensionless) -> "".
std::string unit_suffix(const std::string& unit);

/// A CSV column's name by the one rule of Firn's tables: the quantity's name, dots made '_',
/// then '_' and the unit's suffix unless dimensionless: (time, s) -> time_s, (plate.fz, N) ->
/// plate_fz_N, (stress, kPa) -> stress_kPa, (particles, -) -> particles.
std::string column_name(const std::string& quantity, const std::string& unit);

/// Runs (or checks) a scene. Throws SceneError.
SceneOutcome run_scene(const SceneOptions& options, PluginRegistry& plugins);

}  // namespace firn::scene
