#pragma once
// Helpers shared by the binding files (bindings.cpp, tool_bindings.cpp, run_bindings.cpp): userdata,
// the calling line, method tables.
#include "scene/context.hpp"
#include "scene/lua_args.hpp"

#include <lua.hpp>

#include <new>
#include <string>
#include <vector>

namespace firn::scene {

inline constexpr const char* tool_metatable = "firn.tool";

template <class T>
T* new_userdata(lua_State* L, const char* metatable, const T& value) {
  void* p = lua_newuserdatauv(L, sizeof(T), 0);
  T* object = new (p) T(value);  // trivially destructible: no __gc needed
  luaL_setmetatable(L, metatable);
  return object;
}

/// "file:line" of the Lua line calling the running C function.
std::string calling_line(lua_State* L);
/// The sim a method was called on (argument 1).
SceneSim& self_sim(lua_State* L);
void set_field(lua_State* L, const char* key, double value);
void set_field(lua_State* L, const char* key, const Vec3& value);
/// What sim:particle returns: {position, velocity, angular_velocity, radius}. The journal
/// stores these 10 numbers and rebuilds the table with this on a resume.
struct ParticleView {
  Vec3 position, velocity, angular_velocity;
  double radius;
};
void push_particle(lua_State* L, const ParticleView& particle);

struct Binding {
  const char* name;  ///< as messages call it
  const char* field;
  ThrowingFunction function;
};
void set_functions(lua_State* L, const std::vector<Binding>& bindings);
/// A metatable whose __index is a table of methods.
void new_class(lua_State* L, const char* metatable, const std::vector<Binding>& methods, const Binding& tostring);

/// Warns once when tool `index` is far larger or smaller than the particles (a unit mistake).
void check_tool_size(SceneSim& sim, std::size_t index);
/// sim:tool and the tool class (tool_bindings.cpp).
int sim_tool(lua_State* L);
/// firn.mesh_region: a packing region inside a closed mesh file (tool_bindings.cpp, beside the mesh loading).
int firn_mesh_region(lua_State* L);
void install_tool_class(lua_State* L);
/// The sim methods that run, output, record, call back and query (run_bindings.cpp).
std::vector<Binding> run_methods();

// domain_bindings.cpp: firn.simulation's `domain` table, sim:sink and sim:insert.
/// The `domain` table of firn.simulation (on the stack top), checked against its schema.
Domain read_domain(lua_State* L);
std::vector<Binding> domain_methods();
void install_domain_classes(lua_State* L);
/// The sphere sizes of sim:insert's and sim:pack's keys: one of 'diameter', 'sizes' (mass fractions)
/// and 'lognormal'; throws ArgError naming the key otherwise. Not yet validated (the solver does).
SizeDistribution read_sizes(lua_State* L, Args& args);

}  // namespace firn::scene
