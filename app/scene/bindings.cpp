// The Lua functions of the `firn` table and of the sim, material and wall
// objects. Each reads its arguments through Args (checked against schema.cpp)
// and throws on error; push_lua_function() turns that into a located Lua error.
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

std::string calling_line(lua_State* L) {
  luaL_where(L, 1);
  std::string where = lua_tostring(L, -1);  // "file:line: "
  lua_pop(L, 1);
  while (!where.empty() && (where.back() == ' ' || where.back() == ':')) where.pop_back();
  return where;
}

SceneSim& self_sim(lua_State* L) {
  auto* sim = static_cast<SceneSim**>(luaL_testudata(L, 1, simulation_metatable));
  if (!sim) throw ArgError("call it on a simulation with a colon, sim:method(...); got " + describe_value(L, 1));
  return **sim;
}

void set_field(lua_State* L, const char* key, double value) {
  lua_pushnumber(L, value);
  lua_setfield(L, -2, key);
}
void set_field(lua_State* L, const char* key, const Vec3& value) {
  push_vec3(L, value);
  lua_setfield(L, -2, key);
}

void push_particle(lua_State* L, const ParticleView& particle) {
  lua_createtable(L, 0, 4);
  set_field(L, "position", particle.position);
  set_field(L, "velocity", particle.velocity);
  set_field(L, "angular_velocity", particle.angular_velocity);
  set_field(L, "radius", particle.radius);
}

void set_functions(lua_State* L, const std::vector<Binding>& bindings) {
  for (const auto& b : bindings) {
    push_lua_function(L, b.name, b.function);
    lua_setfield(L, -2, b.field);
  }
}

void new_class(lua_State* L, const char* metatable, const std::vector<Binding>& methods, const Binding& tostring) {
  luaL_newmetatable(L, metatable);
  lua_newtable(L);
  set_functions(L, methods);
  lua_setfield(L, -2, "__index");
  set_functions(L, {tostring});
  lua_pop(L, 1);
}

namespace {

struct WallHandle {
  SceneSim* sim;
  Index wall;
};

WallHandle& self_wall(lua_State* L) {
  auto* wall = static_cast<WallHandle*>(luaL_testudata(L, 1, wall_metatable));
  if (!wall) throw ArgError("call it on a wall with a colon, wall:method(); got " + describe_value(L, 1));
  return *wall;
}

// ---------------------------------------------------------------- firn.params

/// A --set value converted to the type of the parameter's default (on the stack top).
void push_parameter_override(lua_State* L, const std::string& key, const std::string& text) {
  const auto refuse = [&](const std::string& type) {
    return ArgError("--set " + key + "=" + text + ": parameter '" + key + "' is " + type + " like its default, and '" +
                    text + "' is not");
  };
  switch (lua_type(L, -1)) {
    case LUA_TNUMBER: {
      double x = 0;
      const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(x)) throw refuse("a number");
      if (lua_isinteger(L, -1)) {
        if (x != std::floor(x) || std::abs(x) > 9.0e15) throw refuse("an integer");
        lua_pushinteger(L, static_cast<lua_Integer>(x));
      } else {
        lua_pushnumber(L, x);
      }
      return;
    }
    case LUA_TBOOLEAN: {
      static const std::set<std::string> yes{"true", "yes", "on", "1"}, no{"false", "no", "off", "0"};
      if (!yes.count(text) && !no.count(text)) throw refuse("a boolean (true or false)");
      lua_pushboolean(L, yes.count(text) > 0);
      return;
    }
    default: lua_pushlstring(L, text.data(), text.size()); return;
  }
}

std::string parameter_type(lua_State* L, int index) {
  if (lua_type(L, index) == LUA_TBOOLEAN) return "boolean";
  if (lua_type(L, index) == LUA_TNUMBER) return lua_isinteger(L, index) ? "integer" : "number";
  return "string";
}

/// A parameter's value as text: numbers in the shortest form that reads back the same.
std::string parameter_text(lua_State* L, int index) {
  if (lua_type(L, index) == LUA_TBOOLEAN) return lua_toboolean(L, index) ? "true" : "false";
  if (lua_type(L, index) == LUA_TNUMBER) {
    if (lua_isinteger(L, index)) return std::to_string(lua_tointeger(L, index));
    char text[32];
    const auto r = std::to_chars(text, text + sizeof text, lua_tonumber(L, index));
    return std::string(text, r.ptr);
  }
  std::size_t length = 0;
  const char* text = lua_tolstring(L, index, &length);
  return std::string(text, length);
}

/// A scene (or a module it loads) may declare a parameter again: the last declaration counts.
void note_parameter(std::vector<SceneParam>& params, SceneParam param) {
  for (auto& p : params)
    if (p.name == param.name) {
      p = std::move(param);
      return;
    }
  params.push_back(std::move(param));
}

int firn_params(lua_State* L) {
  SceneContext& context = SceneContext::of(L);
  const Args checked(L, 1, schema_of("firn.params"));  // a table whose keys are all names
  lua_newtable(L);
  const int values = lua_gettop(L);
  lua_pushnil(L);
  while (lua_next(L, 1) != 0) {
    const std::string key = lua_tostring(L, -2);  // Args checked that keys are names
    const int type = lua_type(L, -1);
    if (type != LUA_TNUMBER && type != LUA_TSTRING && type != LUA_TBOOLEAN)
      throw ArgError("parameter '" + key + "' must default to a number, string or boolean, got " +
                     describe_value(L, -1));
    context.declared_params.insert(key);
    SceneParam param{key, parameter_type(L, -1), parameter_text(L, -1), parameter_text(L, -1), false};
    lua_pushvalue(L, -2);  // key
    const auto set = context.options.sets.find(key);
    if (set != context.options.sets.end()) {
      lua_pushvalue(L, -2);  // the default, which decides the type
      push_parameter_override(L, key, set->second);
      lua_remove(L, -2);
      param.value = parameter_text(L, -1);
      param.from_set = true;
    } else {
      lua_pushvalue(L, -2);
    }
    note_parameter(context.outcome.params, std::move(param));
    lua_rawset(L, values);
    lua_pop(L, 1);
  }
  return 1;
}

// ------------------------------------------------------------- firn.material

int firn_material(lua_State* L) {
  SceneContext& context = SceneContext::of(L);
  Args args(L, 1, schema_of("firn.material"));
  Material m;
  m.name = args.has("name") ? args.string("name") : "material " + std::to_string(context.materials.size() + 1);
  m.density = args.number("density");
  m.young = args.number("young");
  m.poisson = args.number("poisson");
  m.friction = args.number("friction");
  m.restitution = args.number("restitution");
  m.rolling_friction = args.number("rolling_friction");
  m.validate();  // the schema's ranges should already hold; the solver has the last word
  context.materials.push_back(m);
  new_userdata(L, material_metatable, static_cast<int>(context.materials.size() - 1));
  return 1;
}

const Material& material_at(lua_State* L, int index) {
  return SceneContext::of(L).materials.at(static_cast<std::size_t>(material_index_at(L, index)));
}

int material_field(lua_State* L) {
  const Material& m = material_at(L, 1);
  const std::string key = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : "";
  if (key == "name") {
    lua_pushstring(L, m.name.c_str());
    return 1;
  }
  const std::pair<const char*, double> fields[] = {{"density", m.density},   {"young", m.young},
                                                   {"poisson", m.poisson},   {"friction", m.friction},
                                                   {"restitution", m.restitution},
                                                   {"rolling_friction", m.rolling_friction}};
  for (const auto& [name, value] : fields)
    if (key == name) {
      lua_pushnumber(L, value);
      return 1;
    }
  throw ArgError("a material has no field '" + key + "'");
}

int material_tostring(lua_State* L) {
  lua_pushstring(L, ("firn material '" + material_at(L, 1).name + "'").c_str());
  return 1;
}

// ------------------------------------------------------ firn.box, firn.cylinder

int firn_box(lua_State* L) {
  Args args(L, 1, schema_of("firn.box"));
  const Vec3 lo = args.vec3("min"), hi = args.vec3("max");
  if (!(hi.array() > lo.array()).all()) throw ArgError("key 'max' must be greater than key 'min' in every coordinate");
  new_userdata(L, region_metatable, PackingRegion::box(lo, hi));
  return 1;
}

int firn_cylinder(lua_State* L) {
  Args args(L, 1, schema_of("firn.cylinder"));
  new_userdata(L, region_metatable,
               PackingRegion::cylinder(args.vec3("base"), args.number("radius"), args.number("height")));
  return 1;
}

int region_field(lua_State* L) {
  const PackingRegion& r = *region_at(L, 1);  // only a region's metatable calls it
  const std::string key = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : "";
  const bool mesh = r.kind == PackingRegion::Kind::mesh;
  const bool box = r.kind == PackingRegion::Kind::box || mesh;  // a mesh reads back its bounds as min and max
  if (key == "kind") {
    lua_pushstring(L, mesh ? "mesh" : box ? "box" : "cylinder");
  } else if (key == "volume") {
    lua_pushnumber(L, r.volume());
  } else if (mesh && key == "triangles") {
    lua_pushinteger(L, static_cast<lua_Integer>(r.surface->triangle_count()));
  } else if (box && (key == "min" || key == "max")) {
    push_vec3(L, key == "min" ? r.min : r.max);
  } else if (!box && key == "base") {
    push_vec3(L, r.base);
  } else if (!box && (key == "radius" || key == "height")) {
    lua_pushnumber(L, key == "radius" ? r.radius : r.height);
  } else {
    const std::vector<std::string> fields =
        mesh  ? std::vector<std::string>{"kind", "volume", "min", "max", "triangles"}
        : box ? std::vector<std::string>{"kind", "volume", "min", "max"}
              : std::vector<std::string>{"kind", "volume", "base", "radius", "height"};
    throw ArgError(std::string("a ") + (mesh ? "mesh" : box ? "box" : "cylinder") + " region has no field '" + key +
                   "'" + unknown_name_hint(key, fields));
  }
  return 1;
}

// A plain C function, not a binding: the collector calls it whenever it runs, and
// the checkpoint journal must only see what the script calls.
int region_gc(lua_State* L) {
  if (auto* r = static_cast<PackingRegion*>(luaL_testudata(L, 1, region_metatable))) r->~PackingRegion();
  return 0;
}

int region_tostring(lua_State* L) {
  lua_pushstring(L, ("firn region: " + region_at(L, 1)->describe()).c_str());
  return 1;
}

// ----------------------------------------------------------- firn.simulation

Options read_contact_options(lua_State* L, const Args& args, const ContactLaw& law) {
  Options options;
  std::vector<std::string> known;
  for (const auto& spec : law.option_specs()) known.push_back(spec.name);
  args.push("contact_options");
  if (lua_isnil(L, -1)) {
    lua_pop(L, 1);
    return options;
  }
  lua_pushnil(L);
  while (lua_next(L, -2) != 0) {
    if (lua_type(L, -2) != LUA_TSTRING)
      throw ArgError("key 'contact_options' must hold named options (name = value)");
    const std::string name = lua_tostring(L, -2);
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw ArgError("key 'contact_options': contact law '" + law.name() + "' has no option '" + name + "'" +
                     unknown_name_hint(name, known));
    switch (lua_type(L, -1)) {
      case LUA_TNUMBER: options[name] = lua_tonumber(L, -1); break;
      case LUA_TBOOLEAN: options[name] = static_cast<bool>(lua_toboolean(L, -1)); break;
      case LUA_TSTRING: options[name] = std::string(lua_tostring(L, -1)); break;
      default:
        throw ArgError("key 'contact_options': option '" + name + "' must be a number, boolean or string, got " +
                       describe_value(L, -1));
    }
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  return options;
}

int firn_simulation(lua_State* L) {
  SceneContext& context = SceneContext::of(L);
  Args args(L, 1, schema_of("firn.simulation"));
  SimulationConfig config;
  config.timestep_fraction = args.number("timestep_fraction");
  if (args.has("timestep") == (config.timestep_fraction > 0))
    throw ArgError(config.timestep_fraction > 0
                       ? "give key 'timestep' (s) or key 'timestep_fraction' (of the critical step), not both"
                       : "key 'timestep' is missing: give the step (s), or timestep_fraction (of the critical step)");
  if (args.has("timestep")) config.timestep = args.number("timestep");
  config.gravity = args.vec3("gravity");
  config.skin = args.number("skin");
  config.expected_speed = args.number("expected_speed");
  config.unsafe_timestep = args.boolean("unsafe_timestep");
  config.max_start_overlap = args.number("start_overlap");
  config.sort_every = static_cast<int>(args.integer("sort_every"));
  config.threads = context.options.threads;
  config.communicator = context.options.communicator;
  if (args.has("domain")) {
    args.push("domain");
    config.domain = read_domain(L);
    lua_pop(L, 1);
  }

  const std::string contact = args.string("contact");
  std::unique_ptr<ContactLaw> law;
  try {
    law = context.plugins.create(contact);
  } catch (const Error& e) {
    std::vector<std::string> found;
    for (const auto& f : context.plugins.discover()) found.push_back(f.name);
    found.erase(std::remove(found.begin(), found.end(), contact), found.end());  // it is there, and failed
    const std::string best = closest_match(contact, found);
    if (best.empty()) throw;
    throw Error(std::string(e.what()) + "\n(did you mean '" + best + "'?)");
  }
  const Options options = read_contact_options(L, args, *law);
  law->configure(options);

  SceneSim& sim = context.sims.emplace_back(context, static_cast<int>(context.sims.size() + 1));
  sim.contact = contact;
  sim.contact_options = options;
  sim.simulation = std::make_unique<Simulation>(config);
  sim.simulation->set_contact_law(std::move(law));
  new_userdata(L, simulation_metatable, &sim);
  lua_pushvalue(L, -1);
  sim.self_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  return 1;
}

// --------------------------------------------------------------- firn.result

int firn_rank(lua_State* L) {
  const auto& ranks = SceneContext::of(L).options.communicator;
  lua_pushinteger(L, ranks ? ranks->rank() : 0);
  return 1;
}
int firn_ranks(lua_State* L) {
  const auto& ranks = SceneContext::of(L).options.communicator;
  lua_pushinteger(L, ranks ? ranks->size() : 1);
  return 1;
}

int firn_result(lua_State* L) {
  SceneContext& context = SceneContext::of(L);
  Args args(L, 1, schema_of("firn.result"));
  SceneResult result{args.string("name"), args.number("value"), args.string("unit"), args.string("paper"),
                     args.boolean("nan_expected")};
  context.result_names.push_back(result.name);
  if (context.options.check_only) return 0;  // nothing was stepped: the value means nothing yet
  char value[32];
  std::snprintf(value, sizeof value, "%.6g", result.value);
  context.out << "result " << result.name << " = " << value << " " << result.unit;
  if (!result.paper.empty()) context.out << "   (paper: " << result.paper << ")";
  context.out << "\n" << std::flush;
  context.outcome.results.push_back(std::move(result));
  return 0;
}

// ------------------------------------------------------- particles and walls

void push_group(lua_State* L, std::int64_t first_number, std::int64_t count) {
  lua_createtable(L, 0, 2);
  lua_pushinteger(L, first_number);
  lua_setfield(L, -2, "first");
  lua_pushinteger(L, count);
  lua_setfield(L, -2, "count");
}

struct ParticleKind {
  double radius, density;
  Index material;
  Vec3 velocity, angular_velocity;
};

/// Memory a particle costs in a run: its state, neighbour-list and contact entries,
/// output buffers (measured on granular and bonded scenes; bonds add to it).
constexpr double bytes_per_particle = 800.0;

/// Bytes of memory the machine has available now (MemAvailable), or +inf when unknown.
double available_memory() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kilobytes = 0;
  std::string unit;
  while (meminfo >> key >> kilobytes >> unit)
    if (key == "MemAvailable:") return kilobytes * 1024.0;
  return std::numeric_limits<double>::infinity();
}

std::string format_bytes(double bytes) {
  char text[32];
  if (bytes >= 1e9) std::snprintf(text, sizeof text, "%.3g GB", bytes / 1e9);
  else std::snprintf(text, sizeof text, "%.3g MB", bytes / 1e6);
  return text;
}

/// Before adding about `count` particles: refuses when they and the scene's particles
/// would need more memory than the machine has available, rather than fail mid-way.
void check_particle_memory(const SceneContext& context, double count) {
  double existing = 0;
  for (const SceneSim& sim : context.sims) existing += static_cast<double>(sim.simulation->particles().size());
  const double needed = (existing + count) * bytes_per_particle;
  const double available = available_memory();
  if (!(needed <= available))
    throw ArgError("would make about " + format_number(std::round(count)) + " particles" +
                   (existing > 0 ? " (besides the scene's " + format_number(existing) + ")" : std::string()) +
                   ", needing about " + format_bytes(needed) + " of memory (about " + format_number(bytes_per_particle) +
                   " bytes a particle), but " + format_bytes(available) +
                   " are available: use a smaller region or larger particles (check the units)");
}


ParticleKind particle_kind(SceneSim& sim, const Args& args) {
  const int material = args.material("material");
  return {args.number("radius"), sim.context.materials[static_cast<std::size_t>(material)].density,
          sim.material_id(material), args.vec3("velocity"), args.vec3("angular_velocity")};
}

int sim_particles(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:particles"));
  const ParticleKind kind = particle_kind(sim, args);
  ParticleStore& store = sim.simulation->particles();
  const std::int64_t first = store.next_id + 1;
  args.push("positions");
  const auto n = static_cast<int>(lua_rawlen(L, -1));
  for (int k = 1; k <= n; ++k) {
    lua_rawgeti(L, -1, k);
    const Vec3 x = read_vec3(L, -1, "key 'positions' entry " + std::to_string(k));
    lua_pop(L, 1);
    store.add(x, kind.radius, kind.density, kind.material, kind.velocity, kind.angular_velocity);
  }
  push_group(L, first, n);
  return 1;
}

int sim_lattice(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:lattice"));
  const ParticleKind kind = particle_kind(sim, args);
  const Vec3 lo = args.vec3("min"), hi = args.vec3("max");
  const double spacing = args.number("spacing"), jitter = args.number("jitter");
  if ((hi.array() < lo.array()).any()) throw ArgError("key 'max' must be >= key 'min' in every coordinate");
  // Neighbours come as close as spacing (1 - 2 jitter); touching is fine, overlap is not.
  const double closest = spacing * (1.0 - 2.0 * jitter);
  if (2.0 * kind.radius > closest * (1.0 + 1e-9))
    throw ArgError("key 'radius' = " + format_number(kind.radius) + " m is too large for spacing " +
                   format_number(spacing) + " m and jitter " + format_number(jitter) +
                   ": neighbouring spheres would overlap (radius must be <= " + format_number(closest / 2) + " m)");
  std::int64_t count[3];
  double total = 1.0;
  for (int d = 0; d < 3; ++d) {
    count[d] = static_cast<std::int64_t>(std::floor((hi[d] - lo[d]) / spacing + 1e-9)) + 1;
    total *= static_cast<double>(count[d]);
  }
  constexpr double max_particles = 2e8;  // beyond this it is a unit mistake, not a scene
  if (total > max_particles)
    throw ArgError("would create " + format_number(total) + " particles (more than " + format_number(max_particles) +
                   "); check the units of min, max and spacing");
  check_particle_memory(sim.context, total);

  std::mt19937_64 random(static_cast<std::uint64_t>(args.integer("seed")));
  std::uniform_real_distribution<double> offset(-jitter * spacing, jitter * spacing);
  ParticleStore& store = sim.simulation->particles();
  const std::int64_t first = store.next_id + 1;
  for (std::int64_t k = 0; k < count[2]; ++k)
    for (std::int64_t j = 0; j < count[1]; ++j)
      for (std::int64_t i = 0; i < count[0]; ++i) {
        Vec3 x = lo + spacing * Vec3(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        if (jitter > 0) x += Vec3(offset(random), offset(random), offset(random));
        store.add(x, kind.radius, kind.density, kind.material, kind.velocity, kind.angular_velocity);
      }
  push_group(L, first, static_cast<std::int64_t>(total));
  return 1;
}

int sim_pack(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:pack"));
  const int material = args.material("material");
  PackingRequest request;
  request.region = args.region("region");
  const SizeDistribution sizes = read_sizes(L, args);
  if (sizes.kind == SizeDistribution::Kind::single) request.diameter = sizes.diameter;
  else request.sizes = sizes;
  try {
    sizes.validate();
  } catch (const Error& e) {
    throw ArgError(e.what());
  }
  request.target_density = args.number("density");
  request.particle_density = sim.context.materials[static_cast<std::size_t>(material)].density;
  request.bond_distance = args.number("bond_distance");
  request.seed = static_cast<std::uint64_t>(args.integer("seed"));
  // Several sizes are packed by settling: without a method given, that is the default.
  const bool sized = sizes.kind != SizeDistribution::Kind::single;
  const std::string method = sized && !args.has("method") ? "settling" : args.string("method");
  if (method == "settling") request.method = PackingMethod::settling;
  else if (method != "deposition")
    throw ArgError("key 'method' = \"" + method + "\" is not a packing method: use \"deposition\" or \"settling\"");
  // In a periodic domain a box that spans a periodic axis (x or y) is packed periodic across it.
  const Domain& domain = sim.simulation->config().domain;
  if (domain.any_periodic() && request.region.kind == PackingRegion::Kind::box) {
    const PeriodicBox box = domain.periodic_box();
    for (int a = 0; a < 3; ++a) {
      if (!box.periodic(a)) continue;
      const double tolerance = 1e-9 * box.length[a];
      if (std::abs(request.region.min[a] - domain.min[a]) <= tolerance &&
          std::abs(request.region.max[a] - domain.max[a]) <= tolerance) {
        request.periodic.origin = box.origin;
        request.periodic.length[a] = box.length[a];
      }
    }
  }
  // The count the target density asks for: region volume x density / a sphere's mass.
  const double sphere_mass = request.particle_density * (sizes.kind == SizeDistribution::Kind::single
                                                            ? std::numbers::pi / 6.0 * std::pow(request.diameter, 3)
                                                            : sizes.mean_volume());
  // Above 2e7 the generator refuses with a message about units, which says more.
  const double expected = sphere_mass > 0 ? request.region.volume() * request.target_density / sphere_mass : 0.0;
  if (expected <= 2e7) check_particle_memory(sim.context, expected);
  const PackingResult packing = generate_packing(request);

  const Index material_id = sim.material_id(material);
  ParticleStore& store = sim.simulation->particles();
  const std::int64_t first = store.next_id + 1;
  for (std::size_t k = 0; k < packing.centres.size(); ++k)
    store.add(packing.centres[k], packing.radii[k], request.particle_density, material_id);
  const auto count = static_cast<std::int64_t>(packing.centres.size());
  char line[160];
  std::snprintf(line, sizeof line,
                "pack: %lld particles, density %.1f kg/m3 (target %s), solid fraction %.3f, coordination %.2f%s",
                static_cast<long long>(count), packing.achieved_density, format_number(request.target_density).c_str(),
                packing.solid_fraction, packing.coordination_number,
                request.method == PackingMethod::settling ? (request.periodic.any() ? " (settled, periodic)" : " (settled)")
                                                          : "");
  sim.context.info << line << "\n" << std::flush;

  push_group(L, first, count);
  set_field(L, "density", packing.achieved_density);
  set_field(L, "target_density", request.target_density);
  set_field(L, "solid_fraction", packing.solid_fraction);
  set_field(L, "coordination", packing.coordination_number);
  lua_pushinteger(L, static_cast<lua_Integer>(packing.deposited));
  lua_setfield(L, -2, "deposited");
  lua_pushinteger(L, static_cast<lua_Integer>(packing.removed));
  lua_setfield(L, -2, "removed");
  return 1;
}

int sim_read_packing(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:read_packing"));
  const int material = args.material("material");
  const PackingFile file = read_packing_csv(args.string("file"));
  check_particle_memory(sim.context, static_cast<double>(file.centres.size()));
  sim.context.checkpoints->note_input(args.string("file"));
  const double density = sim.context.materials[static_cast<std::size_t>(material)].density;
  const Index material_id = sim.material_id(material);
  ParticleStore& store = sim.simulation->particles();
  const std::int64_t first = store.next_id + 1;
  for (std::size_t k = 0; k < file.centres.size(); ++k) store.add(file.centres[k], file.radii[k], density, material_id);
  push_group(L, first, static_cast<std::int64_t>(file.centres.size()));
  return 1;
}

int sim_bond(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:bond"));
  Simulation& s = *sim.simulation;
  args.push("particles");
  lua_getfield(L, -1, "first");
  lua_getfield(L, -2, "count");
  if (!lua_isinteger(L, -2) || !lua_isinteger(L, -1))
    throw ArgError("key 'particles' must be a particle group {first, count} (from sim:pack, sim:lattice, ...)");
  const std::int64_t first = lua_tointeger(L, -2), count = lua_tointeger(L, -1);
  lua_pop(L, 3);
  std::vector<Index> members;
  for (std::int64_t number = first; number < first + count; ++number) members.push_back(sim.particle_index(number));
  const std::string law = args.string("law");
  const bool compression_breaks = args.boolean("compression_breaks");
  const double relaxation_time = args.number("relaxation_time");
  const Options options{{"compression_breaks", compression_breaks}, {"relaxation_time", relaxation_time}};
  if (!s.bond_law()) {
    auto bond_law = sim.context.plugins.create_bond(law);
    bond_law->configure(options);
    s.set_bond_law(std::move(bond_law));
    sim.bond_options = options;
  } else if (s.bond_law()->name() != law || sim.bond_options != options) {
    throw ArgError("all bonds of a simulation share one bond law and its options: this sim already uses '" +
                   s.bond_law()->name() + "' with compression_breaks = " +
                   (std::get<bool>(sim.bond_options->at("compression_breaks")) ? "true" : "false") +
                   ", relaxation_time = " + format_number(std::get<double>(sim.bond_options->at("relaxation_time"))) +
                   " s");
  }
  BondParameters p;
  p.radius_ratio = args.number("ratio");
  if (args.has("stiffness") && args.has("young"))
    throw ArgError("give key 'young' (Pa, kn = young / L per bond) or key 'stiffness' (N/m^3, kn itself), not both");
  if (args.has("stiffness")) {
    p.normal_stiffness = args.number("stiffness");
    p.young = 0.0;
  } else {
    p.young = args.number("young");
  }
  p.poisson = args.number("poisson");
  p.normal_strength = args.number("strength");
  p.shear_strength = args.number("shear_strength");
  p.damping = args.number("damping");
  const std::size_t made = members.empty() ? 0 : s.add_bonds_within(members, args.number("distance"), p);
  const std::string stiffness = p.young > 0 ? "young " + format_number(p.young) + " Pa (kn = young / L)"
                                             : "kn " + format_number(p.normal_stiffness) + " N/m^3";
  char line[240];
  std::snprintf(line, sizeof line, "bond: %zu bonds among %lld particles (%.2f per particle), radius ratio %s, %s",
                made, static_cast<long long>(count), count > 0 ? 2.0 * static_cast<double>(made) / static_cast<double>(count) : 0.0,
                format_number(p.radius_ratio).c_str(), stiffness.c_str());
  sim.context.info << line << "\n" << std::flush;
  lua_pushinteger(L, static_cast<lua_Integer>(made));
  return 1;
}

Vec3 unit_vector(const Args& args, const char* key) {
  const Vec3 v = args.vec3(key);
  if (!(v.norm() > 0)) throw ArgError(std::string("key '") + key + "' must not be the zero vector");
  return v.normalized();
}

Vec3 any_perpendicular(const Vec3& n) {
  // Cross with the coordinate axis least aligned with n: never near zero.
  Eigen::Index least;
  n.cwiseAbs().minCoeff(&least);
  return n.cross(Vec3::Unit(least)).normalized();
}

int push_wall(lua_State* L, SceneSim& sim, Wall wall) {
  const Index index = sim.simulation->add_wall(std::move(wall));
  new_userdata(L, wall_metatable, WallHandle{&sim, index});
  return 1;
}

int sim_plane(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:plane"));
  Wall wall;
  wall.kind = Wall::Kind::plane;
  wall.name = args.has("name") ? args.string("name") : "plane " + std::to_string(++sim.planes);
  wall.plane.point = args.vec3("point");
  wall.plane.normal = unit_vector(args, "normal");
  if (args.has("axis_u")) {
    const Vec3 u = unit_vector(args, "axis_u");
    if (std::abs(u.dot(wall.plane.normal)) > 1e-6) throw ArgError("key 'axis_u' must be perpendicular to 'normal'");
    wall.plane.axis_u = u;
  } else {
    wall.plane.axis_u = any_perpendicular(wall.plane.normal);
  }
  wall.plane.half_u = args.number("half_u");
  wall.plane.half_v = args.number("half_v");
  if ((wall.plane.half_u > 0) != (wall.plane.half_v > 0))
    throw ArgError("give both half_u and half_v (a rectangle) or neither (an infinite plane)");
  wall.material = sim.material_id(args.material("material"));
  wall.velocity = args.vec3("velocity");
  return push_wall(L, sim, std::move(wall));
}

int sim_cylinder(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:cylinder"));
  Wall wall;
  wall.kind = Wall::Kind::cylinder;
  wall.name = args.has("name") ? args.string("name") : "cylinder " + std::to_string(++sim.cylinders);
  wall.cylinder.point = args.vec3("point");
  wall.cylinder.axis = unit_vector(args, "axis");
  wall.cylinder.radius = args.number("radius");
  wall.cylinder.inside = args.boolean("inside");
  wall.cylinder.half_height = args.number("half_height");
  wall.material = sim.material_id(args.material("material"));
  wall.velocity = args.vec3("velocity");
  return push_wall(L, sim, std::move(wall));
}

int wall_force(lua_State* L) {
  const WallHandle& handle = self_wall(L);
  push_vec3(L, handle.sim->simulation->walls().at(static_cast<std::size_t>(handle.wall)).force);
  return 1;
}

int wall_name(lua_State* L) {
  const WallHandle& handle = self_wall(L);
  lua_pushstring(L, handle.sim->simulation->walls().at(static_cast<std::size_t>(handle.wall)).name.c_str());
  return 1;
}

int wall_tostring(lua_State* L) {
  const WallHandle& handle = self_wall(L);
  lua_pushstring(L, ("firn wall '" + handle.sim->simulation->walls().at(static_cast<std::size_t>(handle.wall)).name +
                     "'").c_str());
  return 1;
}

int sim_tostring(lua_State* L) {
  const SceneSim& sim = self_sim(L);
  const std::string text = "firn simulation " + std::to_string(sim.number) + " (" +
                           std::to_string(sim.simulation->particles().size()) + " particles, t = " +
                           format_number(sim.simulation->time()) + " s)";
  lua_pushstring(L, text.c_str());
  return 1;
}

}  // namespace

void install_bindings(lua_State* L) {
  std::vector<Binding> sim_methods{{"sim:particles", "particles", sim_particles},
             {"sim:lattice", "lattice", sim_lattice},
             {"sim:pack", "pack", sim_pack},
             {"sim:read_packing", "read_packing", sim_read_packing},
             {"sim:bond", "bond", sim_bond},
             {"sim:plane", "plane", sim_plane},
             {"sim:cylinder", "cylinder", sim_cylinder},
             {"sim:tool", "tool", sim_tool}};
  for (const Binding& b : run_methods()) sim_methods.push_back(b);
  for (const Binding& b : domain_methods()) sim_methods.push_back(b);
  new_class(L, simulation_metatable, sim_methods, {"tostring", "__tostring", sim_tostring});
  new_class(L, wall_metatable, {{"wall:force", "force", wall_force}, {"wall:name", "name", wall_name}},
            {"tostring", "__tostring", wall_tostring});
  install_domain_classes(L);
  install_tool_class(L);

  // Materials read back their fields (ice.density) through an __index function.
  luaL_newmetatable(L, material_metatable);
  set_functions(L, {{"material", "__index", material_field}, {"tostring", "__tostring", material_tostring}});
  lua_pop(L, 1);
  luaL_newmetatable(L, region_metatable);
  set_functions(L, {{"region", "__index", region_field}, {"tostring", "__tostring", region_tostring}});
  lua_pushcfunction(L, region_gc);  // regions may hold a mesh
  lua_setfield(L, -2, "__gc");
  lua_pop(L, 1);

  lua_newtable(L);
  set_functions(L, {{"firn.params", "params", firn_params},
                    {"firn.material", "material", firn_material},
                    {"firn.box", "box", firn_box},
                    {"firn.cylinder", "cylinder", firn_cylinder},
                    {"firn.mesh_region", "mesh_region", firn_mesh_region},
                    {"firn.simulation", "simulation", firn_simulation},
                    {"firn.result", "result", firn_result},
                    {"firn.rank", "rank", firn_rank},
                    {"firn.ranks", "ranks", firn_ranks}});
  lua_setglobal(L, "firn");
}

}  // namespace firn::scene
