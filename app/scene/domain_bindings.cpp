// The domain, the sinks and built-in insertion: firn.simulation's `domain` table, sim:sink and
// sim:insert, and the handles they return (sink:removed, insertion:inserted).
#include "scene/binding_util.hpp"
#include "scene/context.hpp"
#include "scene/lua_args.hpp"

#include <cstddef>
#include <string>

namespace firn::scene {

/// The `domain` table of firn.simulation (on the stack top) under its schema.
Domain read_domain(lua_State* L) {
  Args args(L, lua_gettop(L), schema_of("simulation domain"));
  Domain domain;
  domain.min = args.vec3("min");
  domain.max = args.vec3("max");
  const char* axes[3] = {"x", "y", "z"};
  const auto face = [](const std::string& word) {
    return word == "remove" ? DomainFace::remove : word == "periodic" ? DomainFace::periodic : DomainFace::open;
  };
  for (int a = 0; a < 3; ++a) {
    const std::string text = args.string(axes[a]);
    const auto slash = text.find('/');
    const std::string lower = text.substr(0, slash), upper = slash == std::string::npos ? lower : text.substr(slash + 1);
    domain.faces[static_cast<std::size_t>(2 * a)] = face(lower);
    domain.faces[static_cast<std::size_t>(2 * a + 1)] = face(upper);
  }
  try {
    domain.validate();
  } catch (const Error& e) {
    throw ArgError(std::string("key 'domain': ") + e.what());
  }
  return domain;
}

namespace {

/// A sink's or an insertion's handle: its simulation and its index there.
struct IndexHandle {
  SceneSim* sim;
  Index index;
};

/// The handle a method was called on (argument 1), of the class `metatable`; `call` names the
/// method in the message when it is not one.
const IndexHandle& self_handle(lua_State* L, const char* metatable, const char* call) {
  auto* handle = static_cast<IndexHandle*>(luaL_testudata(L, 1, metatable));
  if (!handle) throw ArgError(std::string("call it with a colon, ") + call + "; got " + describe_value(L, 1));
  return *handle;
}

const Sink& self_sink(lua_State* L) {
  const IndexHandle& h = self_handle(L, sink_metatable, "sink:removed()");
  return h.sim->simulation->sinks().at(static_cast<std::size_t>(h.index));
}

const Insertion& self_insertion(lua_State* L) {
  const IndexHandle& h = self_handle(L, insertion_metatable, "insertion:inserted()");
  return h.sim->simulation->insertions().at(static_cast<std::size_t>(h.index));
}

int sim_sink(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:sink"));
  Sink sink;
  sink.name = args.has("name") ? args.string("name") : "";
  sink.region = args.region("region");
  const Index index = sim.simulation->add_sink(std::move(sink));
  new_userdata(L, sink_metatable, IndexHandle{&sim, index});
  return 1;
}

int sink_removed(lua_State* L) {
  lua_pushinteger(L, static_cast<lua_Integer>(self_sink(L).removed));
  return 1;
}

int sink_tostring(lua_State* L) {
  lua_pushstring(L, ("firn sink '" + self_sink(L).name + "'").c_str());
  return 1;
}

}  // namespace

SizeDistribution read_sizes(lua_State* L, Args& args) {
  SizeDistribution sizes;
  const int given = args.has("diameter") + args.has("sizes") + args.has("lognormal");
  if (given != 1)
    throw ArgError(given == 0 ? "give the spheres' size: key 'diameter', 'sizes' or 'lognormal'"
                              : "give one of keys 'diameter', 'sizes' and 'lognormal', not " + std::to_string(given));
  if (args.has("diameter")) sizes.diameter = args.number("diameter");
  if (args.has("sizes")) {
    sizes.kind = SizeDistribution::Kind::fractions;
    args.push("sizes");
    const lua_Integer n = luaL_len(L, -1);
    for (lua_Integer k = 1; k <= n; ++k) {
      lua_rawgeti(L, -1, k);
      lua_rawgeti(L, -1, 1);
      lua_rawgeti(L, -2, 2);
      if (!lua_istable(L, -3) || !lua_isnumber(L, -2) || !lua_isnumber(L, -1))
        throw ArgError("key 'sizes' entry " + std::to_string(k) + " must be {diameter (m), mass fraction}");
      sizes.fractions.emplace_back(lua_tonumber(L, -2), lua_tonumber(L, -1));
      lua_pop(L, 3);
    }
    lua_pop(L, 1);
  }
  if (args.has("lognormal")) {
    sizes.kind = SizeDistribution::Kind::lognormal;
    args.push("lognormal");
    const auto field = [&](const char* name) {
      lua_getfield(L, -1, name);
      if (!lua_isnumber(L, -1)) throw ArgError(std::string("key 'lognormal' needs a number '") + name + "' (m, or - for sigma)");
      const double v = lua_tonumber(L, -1);
      lua_pop(L, 1);
      return v;
    };
    sizes.median = field("median");
    sizes.sigma = field("sigma");
    sizes.min = field("min");
    sizes.max = field("max");
    lua_pop(L, 1);
  }
  return sizes;
}

namespace {

int sim_insert(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:insert"));
  Insertion insertion;
  insertion.name = args.has("name") ? args.string("name") : "";
  insertion.region = args.region("region");
  const SizeDistribution sizes = read_sizes(L, args);
  if (sizes.kind == SizeDistribution::Kind::single) insertion.diameter = sizes.diameter;
  else insertion.sizes = sizes;
  const int material = args.material("material");
  insertion.material = sim.material_id(material);
  insertion.density = sim.context.materials[static_cast<std::size_t>(material)].density;
  if (args.has("rate") == args.has("mass_rate"))
    throw ArgError(args.has("rate") ? "give key 'rate' (spheres/s) or key 'mass_rate' (kg/s), not both"
                                    : "key 'rate' is missing: give the spheres per second, or mass_rate (kg/s)");
  double sphere_mass = 0.0;  // the mean, by number
  try {
    insertion.distribution().validate();
    sphere_mass = insertion.density * insertion.distribution().mean_volume();
  } catch (const Error& e) {
    throw ArgError("insertion: " + std::string(e.what()));
  }
  insertion.rate = args.has("rate") ? args.number("rate") : args.number("mass_rate") / sphere_mass;
  insertion.velocity = args.vec3("velocity");
  insertion.seed = static_cast<std::uint64_t>(args.integer("seed"));
  insertion.start = args.has("start") ? args.number("start") : sim.simulation->time();
  if (args.has("until_time")) insertion.until_time = args.number("until_time");
  if (args.has("count")) insertion.until_count = static_cast<std::size_t>(args.integer("count"));
  if (args.has("every")) insertion.every = args.number("every");
  try {
    const Index index = sim.simulation->add_insertion(std::move(insertion));
    new_userdata(L, insertion_metatable, IndexHandle{&sim, index});
  } catch (const Error& e) {
    throw ArgError(e.what());
  }
  return 1;
}

int insertion_inserted(lua_State* L) {
  lua_pushinteger(L, static_cast<lua_Integer>(self_insertion(L).inserted));
  return 1;
}

int insertion_tostring(lua_State* L) {
  lua_pushstring(L, ("firn insertion '" + self_insertion(L).name + "'").c_str());
  return 1;
}

}  // namespace

std::vector<Binding> domain_methods() {
  return {{"sim:sink", "sink", sim_sink}, {"sim:insert", "insert", sim_insert}};
}

void install_domain_classes(lua_State* L) {
  new_class(L, sink_metatable, {{"sink:removed", "removed", sink_removed}}, {"tostring", "__tostring", sink_tostring});
  new_class(L, insertion_metatable, {{"insertion:inserted", "inserted", insertion_inserted}},
            {"tostring", "__tostring", insertion_tostring});
}

}  // namespace firn::scene
