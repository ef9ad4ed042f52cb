// The sim methods that run a simulation, write its outputs and records, call back into the
// scene, and read it (sim:output, sim:record, sim:every, sim:run, sim:time, sim:particle, ...).
// bindings.cpp installs them with the rest of the sim class (run_methods()).
#include "scene/binding_util.hpp"

#include <firn/packing.hpp>
#include <firn/plugin.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <cstdio>
#include <limits>
#include <random>
#include <set>

namespace firn::scene {

namespace {

/// An interval shorter than the time step fires at every step: said once, where it is declared.
void warn_interval_below_step(SceneSim& sim, lua_State* L, const char* what, double every, const char* outcome) {
  const double dt = sim.simulation->timestep();
  if (every < dt)
    sim.context.progress << "firn: warning: " << calling_line(L) << ": " << what << ": " << format_number(every)
                         << " s is shorter than the time step " << format_number(dt) << " s: " << outcome
                         << " at every step\n";
}

// ------------------------------------------------- outputs, records, callbacks

int sim_output(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:output"));
  if (sim.output) throw ArgError("a simulation has one particle output, and it was declared at " + sim.output->where);
  io::ParticleFields fields;
  if (args.has("fields")) {
    fields = {false, false, false, false};
    args.push("fields");
    const auto n = static_cast<int>(lua_rawlen(L, -1));
    for (int k = 1; k <= n; ++k) {
      lua_rawgeti(L, -1, k);
      const std::string field = lua_tostring(L, -1);  // Args checked it against the choices
      lua_pop(L, 1);
      if (field == "velocity") fields.velocity = true;
      if (field == "angular_velocity") fields.angular_velocity = true;
      if (field == "force") fields.force = true;
      if (field == "material") fields.material = true;
    }
    lua_pop(L, 1);
  }
  warn_interval_below_step(sim, L, "sim:output every", args.number("every"), "a frame (a file) is written");
  sim.output.emplace(ParticleOutput{args.has("dir") ? args.string("dir") : "", fields,
                                    Schedule(args.number("every"), sim.now(), sim.simulation->timestep()),
                                    calling_line(L), nullptr, nullptr, {}, nullptr});
  return 0;
}

RecordColumn builtin_column(const SceneSim& sim, const std::string& name, const std::vector<std::string>& builtins,
                            int entry) {
  using Source = RecordColumn::Source;
  const auto dot = name.rfind('.');
  if (dot != std::string::npos) {  // TOOL.Q
    const std::string tool_name = name.substr(0, dot), q = name.substr(dot + 1);
    const auto& tools = sim.simulation->tools();
    std::vector<std::string> names;
    for (const auto& t : tools) names.push_back(t.name);
    const auto it = std::find(names.begin(), names.end(), tool_name);
    if (it == names.end())
      throw ArgError("key 'columns' entry " + std::to_string(entry) + ": no tool named '" + tool_name + "'" +
                     unknown_name_hint(tool_name, names) +
                     " (a tool is named by sim:tool's key 'name'; add it before the record)");
    static const std::vector<std::string> quantities = {"fx", "fy", "fz", "tx", "ty", "tz",
                                                        "x",  "y",  "z",  "vx", "vy", "vz"};
    const auto qit = std::find(quantities.begin(), quantities.end(), q);
    if (qit == quantities.end())
      throw ArgError("key 'columns' entry " + std::to_string(entry) + ": unknown tool quantity '" + q + "'" +
                     unknown_name_hint(q, quantities));
    const auto k = qit - quantities.begin();
    RecordColumn column{Source::tool, column_name(name, k < 3 ? "N" : k < 6 ? "N m" : k < 9 ? "m" : "m/s"), LUA_NOREF};
    column.tool = static_cast<Index>(it - names.begin());
    column.quantity = k < 3 ? 'f' : k < 6 ? 't' : k < 9 ? 'x' : 'v';
    column.component = static_cast<int>(k % 3);
    return column;
  }
  struct Builtin {
    const char* name;
    Source source;
    const char* unit;
  };
  static const Builtin sources[] = {
      {"time", Source::time, "s"},          {"step", Source::step, "-"},
      {"kinetic_energy", Source::kinetic_energy, "J"}, {"bonds_intact", Source::bonds_intact, "-"},
      {"bonds_broken", Source::bonds_broken, "-"},     {"max_speed", Source::max_speed, "m/s"},
      {"particles", Source::particles, "-"},          {"contacts", Source::contacts, "-"},
      {"removed", Source::removed, "-"}};
  for (const auto& builtin : sources)
    if (name == builtin.name) return {builtin.source, column_name(name, builtin.unit), LUA_NOREF};
  throw ArgError("key 'columns' entry " + std::to_string(entry) + ": unknown column '" + name + "'" +
                 unknown_name_hint(name, builtins) + "; a computed column is {\"name\", function() ... end}");
}

int sim_record(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:record"));
  const std::vector<std::string>& builtins = args.schema().find("columns")->choices;
  std::vector<RecordColumn> columns;
  args.push("columns");
  const auto n = static_cast<int>(lua_rawlen(L, -1));
  for (int k = 1; k <= n; ++k) {
    lua_rawgeti(L, -1, k);
    if (lua_type(L, -1) == LUA_TSTRING) {
      columns.push_back(builtin_column(sim, lua_tostring(L, -1), builtins, k));
      lua_pop(L, 1);
    } else if (lua_type(L, -1) == LUA_TTABLE && (lua_rawlen(L, -1) == 2 || lua_rawlen(L, -1) == 3) &&
               lua_rawgeti(L, -1, 1) == LUA_TSTRING && lua_rawgeti(L, -2, 2) == LUA_TFUNCTION) {
      const std::string name = lua_tostring(L, -2);
      std::string unit;
      if (lua_rawlen(L, -3) == 3) {  // {"name", function, "unit"}
        if (lua_rawgeti(L, -3, 3) != LUA_TSTRING)
          throw ArgError("key 'columns' entry " + std::to_string(k) + ": the third value, the unit, must be a string "
                         "like \"kPa\", got " + describe_value(L, -1));
        unit = lua_tostring(L, -1);
        lua_pop(L, 1);
      }
      const int ref = luaL_ref(L, LUA_REGISTRYINDEX);  // pops the function
      columns.push_back({RecordColumn::Source::function, column_name(name, unit), ref});
      lua_pop(L, 2);  // name, entry
    } else {
      throw ArgError("key 'columns' entry " + std::to_string(k) +
                     " must be a column name or {\"name\", function() return number end, \"unit\"}");
    }
  }
  lua_pop(L, 1);
  if (columns.empty()) throw ArgError("key 'columns' must name at least one column");
  for (std::size_t a = 0; a < columns.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (columns[a].name == columns[b].name) throw ArgError("key 'columns': column '" + columns[a].name + "' appears twice");
  const std::string file = args.has("file") ? args.string("file") : sim.context.stem + ".csv";
  for (const Record& other : sim.records)
    if (other.file == file) throw ArgError("file '" + file + "' is already recorded (at " + other.where + ")");
  warn_interval_below_step(sim, L, "sim:record every", args.number("every"), "a row is recorded");
  sim.records.push_back(Record{file, std::move(columns),
                               Schedule(args.number("every"), sim.now(), sim.simulation->timestep()),
                               calling_line(L), nullptr});
  return 0;
}

int sim_every(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:every"));
  args.push("call");
  const int ref = luaL_ref(L, LUA_REGISTRYINDEX);
  warn_interval_below_step(sim, L, "sim:every interval", args.number("interval"), "the callback is called");
  sim.callbacks.push_back(
      Callback{ref, Schedule(args.number("interval"), sim.now(), sim.simulation->timestep()), calling_line(L)});
  return 0;
}

int sim_run(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:run"));
  if (args.has("time") == args.has("steps")) throw ArgError("give either time or steps");
  std::int64_t steps = 0;
  if (args.has("steps")) {
    steps = args.integer("steps");
  } else {
    // A duration that is a whole number of steps up to rounding takes exactly that many.
    const double exact = args.number("time") / sim.simulation->timestep();
    if (exact > 9.0e15) throw ArgError("key 'time' is " + format_number(exact) + " steps: too many");
    steps = static_cast<std::int64_t>(std::ceil(exact - 1e-6));
  }
  run_stage(sim, steps, calling_line(L));
  return 0;
}

// -------------------------------------------------------------------- queries

int sim_time(lua_State* L) {
  lua_pushnumber(L, self_sim(L).now());  // in firn check: where the runs so far would have taken it
  return 1;
}
int sim_step_count(lua_State* L) {
  lua_pushinteger(L, self_sim(L).simulation->step_count());
  return 1;
}
int sim_particle_count(lua_State* L) {
  lua_pushinteger(L, static_cast<lua_Integer>(self_sim(L).simulation->particle_count()));
  return 1;
}
int sim_removed(lua_State* L) {
  lua_pushinteger(L, static_cast<lua_Integer>(self_sim(L).simulation->stats().removed));
  return 1;
}
int sim_kinetic_energy(lua_State* L) {
  lua_pushnumber(L, self_sim(L).simulation->kinetic_energy());
  return 1;
}
int sim_max_speed(lua_State* L) {
  lua_pushnumber(L, self_sim(L).simulation->max_speed());
  return 1;
}

int sim_particle(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:particle"));
  const std::int64_t number = args.integer("number");
  if (sim.simulation->ranks() > 1 || sim.context.options.communicator) {
    // Split over ranks: the owner's values, on every rank.
    Simulation::ParticleView v;
    sim.check_particle_number(number);
    if (!sim.simulation->find_particle(number - 1, v))
      throw ArgError("particle " + std::to_string(number) + " no longer exists (removed)");
    push_particle(L, {v.position, v.velocity, v.angular_velocity, v.radius});
    return 1;
  }
  const Index i = sim.particle_index(number);
  const ParticleStore& p = sim.simulation->particles();
  const auto k = static_cast<std::size_t>(i);
  push_particle(L, {p.position[k], p.velocity[k], p.angular_velocity[k], p.radius[k]});
  return 1;
}

int sim_particles_in(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:particles_in"));
  const PackingRegion region = args.region("region");
  const std::vector<Simulation::ParticleRow> rows = sim.simulation->particles_in(region);
  const auto n = static_cast<int>(rows.size());
  lua_createtable(L, 0, 9);
  lua_pushinteger(L, n);
  lua_setfield(L, -2, "count");
  const auto column = [&](const char* name, auto value) {
    lua_createtable(L, n, 0);
    for (int k = 0; k < n; ++k) {
      value(rows[static_cast<std::size_t>(k)]);
      lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, name);
  };
  column("number", [&](const auto& r) { lua_pushinteger(L, static_cast<lua_Integer>(r.id + 1)); });
  column("x", [&](const auto& r) { lua_pushnumber(L, r.view.position.x()); });
  column("y", [&](const auto& r) { lua_pushnumber(L, r.view.position.y()); });
  column("z", [&](const auto& r) { lua_pushnumber(L, r.view.position.z()); });
  column("radius", [&](const auto& r) { lua_pushnumber(L, r.view.radius); });
  column("vx", [&](const auto& r) { lua_pushnumber(L, r.view.velocity.x()); });
  column("vy", [&](const auto& r) { lua_pushnumber(L, r.view.velocity.y()); });
  column("vz", [&](const auto& r) { lua_pushnumber(L, r.view.velocity.z()); });
  return 1;
}

int sim_time_step(lua_State* L) {
  SceneSim& sim = self_sim(L);
  sim.prepare();  // the contact limit needs the prepared law
  const TimeStepReport report = sim.simulation->time_step_report();
  lua_createtable(L, 0, 6);
  set_field(L, "chosen", report.chosen);
  set_field(L, "critical", report.critical);
  set_field(L, "rayleigh", report.rayleigh);
  set_field(L, "contact", report.contact);
  set_field(L, "fraction", report.fraction());
  lua_pushstring(L, report.limited_by.c_str());
  lua_setfield(L, -2, "limited_by");
  return 1;
}

}  // namespace

std::vector<Binding> run_methods() {
  return {{"sim:output", "output", sim_output},
          {"sim:record", "record", sim_record},
          {"sim:every", "every", sim_every},
          {"sim:run", "run", sim_run},
          {"sim:time", "time", sim_time},
          {"sim:step_count", "step_count", sim_step_count},
          {"sim:particle_count", "particle_count", sim_particle_count},
          {"sim:removed", "removed", sim_removed},
          {"sim:kinetic_energy", "kinetic_energy", sim_kinetic_energy},
          {"sim:max_speed", "max_speed", sim_max_speed},
          {"sim:particle", "particle", sim_particle},
          {"sim:particles_in", "particles_in", sim_particles_in},
          {"sim:time_step", "time_step", sim_time_step}};
}

}  // namespace firn::scene
