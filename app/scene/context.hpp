#pragma once
// Internal state of a scene while its script runs, shared by the bindings
// (bindings.cpp), the run loop (run_loop.cpp) and run_scene (scene.cpp).
#include "scene/checkpoint.hpp"
#include "scene/scene.hpp"

#include <firn/io.hpp>
#include <firn/simulation.hpp>

#include <lua.hpp>

#include <array>
#include <deque>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace firn::scene {

class SceneContext;

/// Due times of an interval event: the multiples k * every of simulated time.
/// An event fires at the first step at or after its due time.
class Schedule {
 public:
  /// Starts at the first due time at or after `now`.
  Schedule(double every, double now, double dt);
  double every() const { return every_; }
  bool due(double now) const;
  /// Marks every due time up to `now` as done.
  void fired(double now);
  /// The index k of the next due time k * every (checkpoints save it).
  std::int64_t next() const { return next_; }
  void set_next(std::int64_t next) { next_ = next; }
  /// Steps from `now` until the event is due (>= 1).
  std::int64_t steps_until_due(double now) const;
  /// How often it would fire in a run that ends at `end`; marks those as done (check mode).
  std::int64_t plan_until(double end);

 private:
  double every_, tolerance_;
  double dt_;
  std::int64_t next_;  ///< index k of the next due time k * every
};

struct ParticleOutput {
  std::string dir;  ///< as the scene gave it, "" for the default (SceneSim::output_dir() decides)
  io::ParticleFields fields;
  Schedule schedule;
  std::string where;  ///< "file:line:" of the sim:output call
  std::unique_ptr<io::ParticleSeriesWriter> writer;  ///< opened when it first fires
  std::unique_ptr<io::BondSeriesWriter> bond_writer;  ///< opened when a frame has bonds to show
  std::vector<std::unique_ptr<io::ToolSeriesWriter>> tool_writers;  ///< per tool, opened at its first frame
  std::unique_ptr<io::WallSeriesWriter> wall_writer;  ///< opened at the first frame of a simulation with walls
};

struct RecordColumn {
  enum class Source { time, step, kinetic_energy, max_speed, particles, removed, contacts, bonds_intact, bonds_broken,
                      function, tool };
  Source source;
  std::string name;
  int function_ref = LUA_NOREF;  ///< Source::function: the Lua function in the registry
  // Source::tool, "NAME.fx": the tool, the quantity ('f' mean force, 't' mean torque,
  // 'x' pivot position, 'v' pivot velocity), the component, and the sums at the last row.
  Index tool = -1;
  char quantity = 'f';
  int component = 0;
  ForceMark last_row{};
};

struct Record {
  std::string file;
  std::vector<RecordColumn> columns;
  Schedule schedule;
  std::string where;
  std::unique_ptr<io::CsvTable> table;  ///< opened when it first fires
};

struct Callback {
  int function_ref;
  Schedule schedule;
  std::string where;
};

/// One firn.simulation of the scene and what the scene attached to it.
struct SceneSim {
  SceneSim(SceneContext& context, int number) : context(context), number(number) {}

  SceneContext& context;
  int number;  ///< 1-based, for messages
  std::unique_ptr<Simulation> simulation;
  std::string contact;
  std::optional<Options> bond_options;  ///< set by the first sim:bond, which loads the bond law
  Options contact_options;
  std::vector<Index> material_ids;  ///< per scene material: id in simulation->materials(), -1 unused
  std::optional<ParticleOutput> output;
  // Deques: callbacks may add records while the run loop holds references to others.
  std::deque<Record> records;
  std::deque<Callback> callbacks;
  int self_ref = LUA_NOREF;  ///< the sim userdata, passed to callbacks
  int runs = 0;
  bool running = false;
  double planned_time = 0.0;  ///< check mode: where the runs so far would have taken it
  std::int64_t planned_steps = 0;
  int planes = 0, cylinders = 0;
  /// Per tool: where tool:mean_force() last read its sums.
  struct ToolMark {
    ForceMark mean_force;
    bool size_checked = false;  ///< the unit-mistake warning was considered
  };
  std::vector<ToolMark> tool_marks;

  /// Simulation::prepare() when the set-up changed since the last one: prepare()
  /// resets the contact history, so it must not run between stages of one set-up.
  void prepare();
  /// Registers the scene material in the simulation on first use.
  Index material_id(int scene_material);
  /// Index in the particle store of particle `number` (1-based, creation order).
  Index particle_index(std::int64_t number);
  /// Throws ArgError when no particle was ever given `number` (1 to the count made).
  void check_particle_number(std::int64_t number) const;
  std::filesystem::path output_dir() const;
  /// The simulated time events are scheduled from: the real time, or the planned one in check mode.
  double now() const;
  /// The set-up prepare() last saw, for checkpoints: (particles, materials, walls, tools), or all -1.
  std::array<std::int64_t, 4> prepared_set_up() const;
  void restore_prepared_set_up(const std::array<std::int64_t, 4>& set_up);

 private:
  std::vector<Index> index_of_id_;  ///< cache, rebuilt when the solver re-sorted
  struct SetUp {
    std::size_t particles, materials, walls, tools;
    bool operator==(const SetUp&) const = default;
  };
  std::optional<SetUp> prepared_for_;
};

class SceneContext {
 public:
  SceneContext(const SceneOptions& options, PluginRegistry& plugins);
  ~SceneContext();
  SceneContext(const SceneContext&) = delete;
  SceneContext& operator=(const SceneContext&) = delete;

  static SceneContext& of(lua_State* L);

  /// Throws ArgError when a --set key was not declared by firn.params, and keeps the message
  /// (with the scene's name) in bad_usage; `when` ends it ("before the first sim:run").
  void check_sets_declared(const std::string& when) const;
  void note_output_dir(const std::filesystem::path& dir);

  const SceneOptions& options;
  PluginRegistry& plugins;
  std::ostream& out;
  std::ostream& progress;
  std::ostream& info;
  std::ostream& warnings;
  std::string stem;  ///< scene file name without extension
  lua_State* L;
  std::vector<Material> materials;
  std::deque<SceneSim> sims;
  std::set<std::string> declared_params;
  bool sets_checked = false;        ///< the --set keys were checked at the scene's first call after firn.params
  mutable std::string bad_usage;    ///< why a --set key is bad usage, once found
  std::vector<std::string> result_names;  ///< also in check mode, where results are not computed
 private:
  SceneOutcome own_outcome_;
 public:
  SceneOutcome& outcome;  ///< options.live, or a member of its own
  std::unique_ptr<Checkpoints> checkpoints;
};

/// The sim's output folder, created (and noted among the outcome's folders).
/// After an interrupt's checkpoint: the scene's Lua code stops at its next instruction.
void stop_lua_now(lua_State* L);

std::filesystem::path prepared_output_dir(SceneSim& sim);

/// Installs the `firn` table and the metatables (bindings.cpp).
void install_bindings(lua_State* L);

/// sim:run: steps `steps` steps firing the events, or in check mode reports
/// the stage (run_loop.cpp). `where` is the calling line.
void run_stage(SceneSim& sim, std::int64_t steps, const std::string& where);

/// The check report's closing lines (run_loop.cpp).
void report_check_summary(SceneContext& context);

}  // namespace firn::scene
