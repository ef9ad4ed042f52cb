#pragma once
// Checkpoints and resume of a scene (docs/checkpoints.md).
//
// A scene is a Lua program that steps simulations with sim:run, and Lua's own
// state (its stack, closures, coroutines) cannot be written to a file. So a
// resumed run runs the script again, fast: the solver state is read from the
// checkpoint, and what the script saw the first time is fed to it again.
// - The journal records, in order, the results of every binding the script
//   called outside a running sim:run, and at the end of each sim:run the values
//   the script holds (locals, upvalues, user globals, the random generator), which
//   the callbacks may have changed during the run.
// - Resuming, the script runs from the start: each binding returns its journaled
//   results, a sim:run that had finished steps nothing and puts back the values
//   it ended with, and the sim:run the checkpoint was taken in restores the
//   simulations, the events and the output from the checkpoint and steps on.
// So the script takes the same path and sees the same values as the run that
// wrote the checkpoint, and the resumed run gives the same results bit for bit.
#include <firn/state_stream.hpp>

#include <lua.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace firn::scene {

class SceneContext;
struct SceneSim;

/// A run's checkpoint in its folder (over MPI ranks: the manifest).
inline constexpr const char* checkpoint_file_name = "checkpoint.firn";

/// What a checkpoint says of the run that wrote it.
struct CheckpointHeader {
  std::string scene;            ///< its absolute path
  std::uint64_t scene_hash = 0;
  std::string dir;              ///< the folder it ran from
  std::string out_dir;          ///< its --out as given
  std::map<std::string, std::string> sets;
  std::vector<std::pair<std::string, std::uint64_t>> inputs;  ///< the files it read, their hashes
};
/// The bytes of a checkpoint file (or a rank's part of one); throws SceneError naming it, and
/// `what` it is, when it cannot be read.
std::string read_checkpoint_file(const std::filesystem::path& path, const std::string& what = "");
/// The header of a checkpoint of one process (nullopt: none, a manifest over MPI ranks, another
/// format or damaged).
std::optional<CheckpointHeader> checkpoint_header(const std::filesystem::path& file);

/// Where a run stands inside sim:run: its first and last step.
struct RunSpan {
  std::int64_t first_step, last_step;
};

class Checkpoints {
 public:
  explicit Checkpoints(SceneContext& context);
  ~Checkpoints();

  /// The checkpoint file of this run: FOLDER/checkpoint.firn, FOLDER the --out folder
  /// or out/<scene stem>.
  std::filesystem::path file() const;

  /// --resume: reads `file` and switches to replay. Throws SceneError when the
  /// checkpoint does not belong to this scene.
  void start_resume(const std::filesystem::path& file);

  /// After a binding returned `results` values (on the stack): records them, or in
  /// replay puts the journaled ones in their place. Returns the result count.
  int binding_returned(lua_State* L, const char* name, int results);
  /// Before a binding runs: in replay, a query (it only reads the simulation) pushes its
  /// journaled results instead and returns their count; -1: run the binding.
  int replayed_query(lua_State* L, const char* name);

  /// At sim:run in replay, before the checkpoint's run: this run had finished.
  bool skips_finished_run() const;
  /// Puts back the values the script held when that run ended.
  void skip_finished_run(SceneSim& sim, const std::string& where);
  /// At sim:run in replay: this is the run the checkpoint was taken in.
  bool resumes_here() const;
  /// Restores every simulation, its events and output; returns the run's span.
  RunSpan resume_run(SceneSim& sim, const std::string& where);

  /// Between chunks of a run: writes a checkpoint when the interval has passed or an
  /// interrupt (SIGINT) asked for one, then stops on the interrupt.
  void between_chunks(SceneSim& sim, RunSpan span, const std::string& where);
  /// At the end of a sim:run (record mode): journals the values the script holds.
  void run_finished();
  /// The message of the interrupt that stopped the run, or nullptr.
  const std::string* interrupted() const { return interrupted_.empty() ? nullptr : &interrupted_; }
  /// The interrupt hook stopped the scene's Lua code (no checkpoint): `message` says where.
  void stopped_in_lua(std::string message) { interrupted_ = std::move(message); }
  /// Whether a running callback was given its grace after an interrupt (see interrupt_scene_lua).
  bool lua_grace_given() const { return lua_grace_given_; }
  void give_lua_grace() { lua_grace_given_ = true; }
  /// The scene ended: its checkpoint is no longer needed. Removes it only when this run
  /// wrote it or resumed from it: never another run's resume point.
  void scene_finished();

  /// The scene read `path` (a mesh, a packing, a Lua module): its content is hashed
  /// into the checkpoints, and a resume is refused when it has changed.
  void note_input(const std::filesystem::path& path);
  /// Makes dofile, loadfile and require note the files they read.
  void track_inputs(lua_State* L);

  /// Writes a checkpoint now; throws Error naming the file when it cannot (the last one stays).
  void write(SceneSim& sim, RunSpan span, const std::string& where);

 private:
  /// Reads the journal's next entry, which must be a call of `name` with `results` results
  /// (any count when < 0); returns its count, or particle_entry_results for a sim:particle
  /// entry, whose 10 numbers follow. Throws Error (the scene or a file changed) otherwise.
  int journaled_call(const char* name, int results);
  static constexpr int particle_entry_results = -2;
  enum class Mode { off, record, replay };
  struct Loaded;
  bool script_outside_runs() const;
  SceneContext& context_;
  Mode mode_;
  StateWriter journal_;              ///< record: every entry so far
  std::unique_ptr<Loaded> loaded_;   ///< replay: the checkpoint being resumed
  std::chrono::steady_clock::time_point last_written_;
  std::string interrupted_;
  bool lua_grace_given_ = false;
  std::vector<std::pair<std::string, std::uint64_t>> inputs_;  ///< files the scene read, their hashes
  bool wrote_ = false;               ///< this run wrote file() at least once
  std::filesystem::path resumed_from_;  ///< the checkpoint file this run resumed
  int rank_slot_ = -1;              ///< over MPI ranks: the slot of the last checkpoint (checkpoint_ranks.hpp)
  std::int64_t runs_started_ = 0;   ///< sim:run calls so far, of all simulations
  std::uint64_t state_[4];          ///< math.random's generator (xoshiro256**)
  friend int checkpoint_random(lua_State* L);
  friend int checkpoint_randomseed(lua_State* L);
  void seed(std::uint64_t seed);
  std::uint64_t next_random();
  void write_lua_state(lua_State* L, StateWriter& out);
  void read_lua_state(lua_State* L, StateReader& in);

 public:
  /// Replaces math.random and math.randomseed by a generator whose state the
  /// checkpoints hold (Lua's own hides it); seeded with 0 at the start, so a scene
  /// that never seeds is still the same every run.
  void install_random(lua_State* L);
  /// Remembers the globals and library tables that exist before the script runs.
  void note_baseline(lua_State* L);
  /// Counts a sim:run (record and replay alike).
  void run_started() { ++runs_started_; }
};

}  // namespace firn::scene
