#include "scene/scene.hpp"
#include "scene/sandbox.hpp"

#include "scene/context.hpp"
#include "scene/lua_args.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string_view>
#include <iostream>

namespace firn::scene {

// ------------------------------------------------------------------ SceneSim

void SceneSim::prepare() {
  // Over MPI ranks a rank's count changes as particles move between ranks; the ids issued are the
  // same on every rank and grow only when the scene adds particles (every rank decides alike).
  const std::size_t particles = context.options.communicator ? static_cast<std::size_t>(simulation->particles().next_id)
                                                             : simulation->particles().size();
  const SetUp now{particles, simulation->materials().size(), simulation->walls().size(), simulation->tools().size()};
  if (prepared_for_ == now) return;
  simulation->prepare();
  prepared_for_ = now;
}

Index SceneSim::material_id(int scene_material) {
  const auto k = static_cast<std::size_t>(scene_material);
  if (material_ids.size() <= k) material_ids.resize(context.materials.size(), -1);
  if (material_ids[k] < 0) material_ids[k] = simulation->materials().add(context.materials[k]);
  return material_ids[k];
}

void SceneSim::check_particle_number(std::int64_t number) const {
  const std::int64_t last = simulation->particles().next_id;
  if (number < 1 || number > last)
    throw ArgError("there is no particle " + std::to_string(number) + " (particles are 1 to " + std::to_string(last) + ")");
}

Index SceneSim::particle_index(std::int64_t number) {
  const ParticleStore& p = simulation->particles();
  check_particle_number(number);
  const std::int64_t id = number - 1;
  const auto k = static_cast<std::size_t>(id);
  // The solver re-sorts particles for locality; ids stay, indices change.
  const auto stale = [&] {
    return index_of_id_.size() != static_cast<std::size_t>(p.next_id) || index_of_id_[k] < 0 ||
           static_cast<std::size_t>(index_of_id_[k]) >= p.size() ||
           p.id[static_cast<std::size_t>(index_of_id_[k])] != id;
  };
  if (stale()) {
    index_of_id_.assign(static_cast<std::size_t>(p.next_id), -1);
    for (std::size_t i = 0; i < p.size(); ++i) index_of_id_[static_cast<std::size_t>(p.id[i])] = static_cast<Index>(i);
  }
  if (index_of_id_[k] < 0)
    throw ArgError("particle " + std::to_string(number) +
                   " no longer exists (removed: it left through a remove face of the domain, or entered a sink)");
  return index_of_id_[k];
}

std::filesystem::path SceneSim::output_dir() const {
  const auto& cli_dir = context.options.out_dir;
  if (cli_dir.empty() && output && !output->dir.empty()) return output->dir;
  std::filesystem::path dir = cli_dir.empty() ? std::filesystem::path("out") / context.stem : cli_dir;
  // A second simulation of the scene must not overwrite the first one's files.
  if (number > 1) dir /= "simulation_" + std::to_string(number);
  return dir;
}

std::array<std::int64_t, 4> SceneSim::prepared_set_up() const {
  if (!prepared_for_) return {-1, -1, -1, -1};
  const SetUp& s = *prepared_for_;
  return {static_cast<std::int64_t>(s.particles), static_cast<std::int64_t>(s.materials),
          static_cast<std::int64_t>(s.walls), static_cast<std::int64_t>(s.tools)};
}

void SceneSim::restore_prepared_set_up(const std::array<std::int64_t, 4>& s) {
  if (s[0] < 0) prepared_for_.reset();
  else prepared_for_ = SetUp{static_cast<std::size_t>(s[0]), static_cast<std::size_t>(s[1]),
                             static_cast<std::size_t>(s[2]), static_cast<std::size_t>(s[3])};
}

double SceneSim::now() const { return context.options.check_only ? planned_time : simulation->time(); }

// -------------------------------------------------------------- SceneContext

namespace {

/// The scene's Lua state while one runs, for interrupt_scene_lua.
std::atomic<lua_State*> active_lua{nullptr};
static_assert(std::atomic<lua_State*>::is_always_lock_free);

/// Set on an interrupt (see interrupt_scene_lua): stops the Lua code where it is, or,
/// inside sim:run, gives a callback lua_interrupt_grace instructions to return first.
/// Raises with luaL_error-style messages: no C++ object may live across lua_error here.
void interrupt_hook(lua_State* L, lua_Debug* ar) {
  SceneContext& context = SceneContext::of(L);
  Checkpoints& checkpoints = *context.checkpoints;
  bool in_run = false;
  for (const SceneSim& sim : context.sims) in_run = in_run || sim.running;
  const std::string* done = checkpoints.interrupted();
  if (!done && in_run && !checkpoints.lua_grace_given()) {
    checkpoints.give_lua_grace();
    lua_sethook(L, interrupt_hook, LUA_MASKCOUNT, lua_interrupt_grace);
    return;
  }
  if (!done) {
    lua_getinfo(L, "Sl", ar);
    std::string where = std::string(ar->short_src) + ":" + std::to_string(ar->currentline);
    checkpoints.stopped_in_lua(
        "interrupted at " + where +
        (in_run ? ", in a callback or record column that had not returned " + std::to_string(lua_interrupt_grace) +
                      " Lua instructions after the interrupt: no checkpoint was written (the last one, if any, is kept)"
                : ", in the scene's Lua code outside sim:run: no checkpoint was written"));
    done = checkpoints.interrupted();
  }
  // Again at every instruction, so that a pcall in the scene cannot swallow the stop.
  lua_sethook(L, interrupt_hook, LUA_MASKCOUNT, 1);
  lua_pushstring(L, done->c_str());
  lua_error(L);
}

/// DIR/../share/firn/NAME beside the running program (an installed or unpacked package, wherever its
/// root is), when that folder exists; before the configured folders, so that a package run from
/// another root uses its own files rather than a source tree's.
std::optional<std::filesystem::path> installed_data_dir(const char* name) {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return std::nullopt;
  const std::filesystem::path dir = (exe.parent_path() / ".." / "share" / "firn" / name).lexically_normal();
  if (!std::filesystem::is_directory(dir, error)) return std::nullopt;
  return dir;
}

/// firn.snow: the paper's snow types, a Lua file among the resources (resources/snow.lua).
void install_snow_presets(lua_State* L) {
  std::vector<std::filesystem::path> dirs;
  if (const char* env = std::getenv("FIRN_RESOURCE_DIR")) dirs.emplace_back(env);
  if (const auto installed = installed_data_dir("resources")) dirs.push_back(*installed);
  std::string_view list = FIRN_RESOURCE_DIRS;
  while (!list.empty()) {
    const auto colon = list.find(':');
    dirs.emplace_back(std::string(list.substr(0, colon)));
    list = colon == std::string_view::npos ? std::string_view() : list.substr(colon + 1);
  }
  std::string looked;
  lua_getglobal(L, "firn");
  for (const auto& dir : dirs) {
    const std::filesystem::path file = dir / "snow.lua";
    looked += (looked.empty() ? "" : ", ") + file.string();
    std::error_code error;
    if (!std::filesystem::is_regular_file(file, error)) continue;
    if (luaL_dofile(L, file.c_str()) != LUA_OK) {
      const std::string message = lua_tostring(L, -1);
      lua_pop(L, 2);
      throw SceneError("cannot load the snow presets: " + message);
    }
    lua_setfield(L, -2, "snow");
    lua_pop(L, 1);
    return;
  }
  // Not found: firn.snow still exists and says so when a scene uses it.
  const std::string message = "firn.snow: resources/snow.lua was not found (looked for " + looked +
                              "; set FIRN_RESOURCE_DIR to the folder holding it)";
  luaL_dostring(L, ("return setmetatable({}, { __index = function() error([[" + message + "]], 2) end })").c_str());
  lua_setfield(L, -2, "snow");
  lua_pop(L, 1);
}

/// `require "lib.NAME"` finds the scene's own folder's lib/NAME.lua first, then Firn's scenes
/// (FIRN_SCENE_DIRS: the source tree's, then the installed copy), then Lua's default places.
void set_module_path(lua_State* L, const std::filesystem::path& scene) {
  std::string path;
  const auto add = [&](const std::filesystem::path& dir) {
    const std::string d = dir.empty() ? "." : dir.string();
    path += d + "/?.lua;" + d + "/?/init.lua;";
  };
  add(scene.parent_path());
  if (const auto installed = installed_data_dir("scenes")) add(*installed);
  std::string_view list = FIRN_SCENE_DIRS;
  while (!list.empty()) {
    const auto colon = list.find(':');
    add(std::filesystem::path(std::string(list.substr(0, colon))));
    list = colon == std::string_view::npos ? std::string_view() : list.substr(colon + 1);
  }
  lua_getglobal(L, "package");
  lua_getfield(L, -1, "path");
  path += lua_tostring(L, -1);
  lua_pop(L, 1);
  lua_pushstring(L, path.c_str());
  lua_setfield(L, -2, "path");
  lua_pop(L, 1);
}

/// print, as Lua's, but into the scene's output stream (std::cout for `firn run`), so that
/// what a scene prints lands in the run's log.txt, in order with the rest.
int scene_print(lua_State* L) {
  std::ostream& out = SceneContext::of(L).out;
  const int n = lua_gettop(L);
  for (int k = 1; k <= n; ++k) {
    std::size_t length = 0;
    const char* text = luaL_tolstring(L, k, &length);
    if (k > 1) out << '\t';
    out.write(text, static_cast<std::streamsize>(length));
    lua_pop(L, 1);
  }
  out << '\n' << std::flush;
  return 0;
}

}  // namespace

SceneContext::SceneContext(const SceneOptions& options, PluginRegistry& plugins)
    : options(options),
      plugins(plugins),
      out(options.out ? *options.out : std::cout),
      progress(options.progress ? *options.progress : std::cerr),
      info(options.info ? *options.info : out),
      warnings(options.warnings ? *options.warnings : std::cerr),
      stem(options.path.stem().string()),
      L(luaL_newstate()),
      outcome(options.live ? *options.live : own_outcome_) {
  if (!L) throw SceneError("cannot create a Lua state (out of memory)");
  *static_cast<SceneContext**>(lua_getextraspace(L)) = this;
  luaL_openlibs(L);
  set_module_path(L, options.path);
  lua_register(L, "print", scene_print);
  install_bindings(L);
  install_snow_presets(L);
  checkpoints = std::make_unique<Checkpoints>(*this);
  checkpoints->install_random(L);
  checkpoints->track_inputs(L);
  if (options.check_only || options.sandbox) {
    const std::filesystem::path scene_dir = std::filesystem::absolute(options.path).parent_path();
    const std::filesystem::path out_dir = options.out_dir.empty() ? std::filesystem::path("out") / stem : options.out_dir;
    // firn check reads what it likes and writes only where a run would; --sandbox also reads only
    // below the scene's folder and the output folder.
    SandboxFolders folders;
    folders.write = {scene_dir, out_dir};
    folders.read_anywhere = options.check_only && !options.sandbox;
    sandbox_lua(L, folders, options.check_only ? "firn check" : "firn run --sandbox");
  }
  checkpoints->note_baseline(L);
  set_return_hook(L, [](lua_State* L, const char* name, int results) {
    return SceneContext::of(L).checkpoints->binding_returned(L, name, results);
  });
  set_call_hook(L, [](lua_State* L, const char* name) {
    SceneContext& context = SceneContext::of(L);
    // A misspelt --set key is found at the scene's first call after its parameters, before a
    // packing or a mesh costs minutes.
    if (!context.sets_checked && !context.declared_params.empty() && std::string_view(name) != "firn.params") {
      context.sets_checked = true;
      context.check_sets_declared("before the scene's set-up");
    }
    return context.checkpoints->replayed_query(L, name);
  });
  if (!options.check_only && options.interrupt) {
    active_lua.store(L);
    if (options.interrupt->load()) interrupt_scene_lua();  // it came before the state existed
  }
}

// Lua goes first: its registry holds references into the simulations' events.
SceneContext::~SceneContext() {
  lua_State* expected = L;
  active_lua.compare_exchange_strong(expected, nullptr);
  lua_close(L);
}

void stop_lua_now(lua_State* L) { lua_sethook(L, interrupt_hook, LUA_MASKCOUNT, 1); }

SceneContext& SceneContext::of(lua_State* L) { return **static_cast<SceneContext**>(lua_getextraspace(L)); }

void SceneContext::check_sets_declared(const std::string& when) const {
  const std::vector<std::string> declared(declared_params.begin(), declared_params.end());
  for (const auto& [key, value] : options.sets) {
    if (declared_params.count(key)) continue;
    const std::string close = closest_match(key, declared);
    std::string list;
    for (const auto& d : declared) list += (list.empty() ? "" : ", ") + d;
    const std::string message = "--set " + key + "=" + value + ": no firn.params call declares '" + key + "' " +
                                when + (close.empty() ? "" : " (did you mean '" + close + "'?)") +
                                "; declared: " + (list.empty() ? "none" : list);
    bad_usage = options.path.string() + ": " + message;
    throw ArgError(message);
  }
}

void SceneContext::note_output_dir(const std::filesystem::path& dir) {
  auto& dirs = outcome.output_dirs;
  if (std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(dir);
}

// ------------------------------------------------------------- column names

std::string unit_suffix(const std::string& unit) {
  std::string text;
  for (const char c : unit) {
    if (std::isalnum(static_cast<unsigned char>(c))) text += c;
    else if (c == '/') text += "_per_";
    else if (c == '%') text += "percent";
    else if (c == '^') continue;
    else if (!text.empty() && text.back() != '_') text += '_';
  }
  while (!text.empty() && text.back() == '_') text.pop_back();
  while (!text.empty() && text.front() == '_') text.erase(0, 1);
  return text;
}

std::string column_name(const std::string& quantity, const std::string& unit) {
  std::string name = quantity;
  for (char& c : name)
    if (c == '.' || c == ' ') c = '_';
  const std::string suffix = unit_suffix(unit);
  return suffix.empty() ? name : name + "_" + suffix;
}

// ----------------------------------------------------------------- run_scene

void interrupt_scene_lua() noexcept {
  // As lua.c does for Ctrl-C: lua_sethook may be called from a signal handler. The hook runs
  // at the Lua code's next instruction (Linux gives a process's signal to its main thread,
  // the one running Lua, unless that thread blocks it).
  if (lua_State* L = active_lua.load()) lua_sethook(L, interrupt_hook, LUA_MASKCOUNT, 1);
}

SceneOutcome run_scene(const SceneOptions& options, PluginRegistry& plugins) {
  const std::string path = options.path.string();
  std::error_code error;
  if (!std::filesystem::is_regular_file(options.path, error))
    throw SceneError("scene file '" + path + "' does not exist or is not a file");
  try {
    SceneContext context(options, plugins);
    lua_State* L = context.L;
    if (!options.resume.empty() && !options.check_only) context.checkpoints->start_resume(options.resume);
    if (luaL_loadfile(L, path.c_str()) != LUA_OK) throw SceneError(lua_tostring(L, -1));
    try {
      protected_call(L, 0, 0);
    } catch (const LuaError&) {
      // An interrupt travels through Lua as an error: give it back its kind.
      if (const std::string* message = context.checkpoints->interrupted()) throw Interrupted(*message);
      if (!context.bad_usage.empty()) throw BadUsage(context.bad_usage);
      throw;
    }
    try {
      context.check_sets_declared("anywhere in the scene");
    } catch (const ArgError&) {
      throw BadUsage(context.bad_usage);
    }
    if (options.check_only) report_check_summary(context);
    for (auto& sim : context.sims)
      for (auto& record : sim.records)
        if (record.table) record.table->flush();
    context.checkpoints->scene_finished();
    return context.outcome;
  } catch (const SceneError&) {
    throw;
  } catch (const LuaError& e) {
    throw SceneError(e.what());  // Lua's message already names file and line
  } catch (const std::bad_alloc&) {
    throw SceneError(path + ": out of memory: an allocation failed (the scene needs more memory than the machine, or "
                            "the limit set by ulimit -v, allows)");
  } catch (const std::exception& e) {
    throw SceneError(path + ": " + e.what());
  }
}

}  // namespace firn::scene
