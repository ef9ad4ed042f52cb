#pragma once
// Reading Lua values into C++ under the scene schema. Bindings never raise Lua
// errors themselves (a longjmp would skip C++ destructors): they throw, and
// the wrapper made by lua_function() turns the exception into a Lua error at
// the calling line, "file:line: function: message".
#include "scene/schema.hpp"

#include <firn/packing.hpp>
#include <firn/types.hpp>

#include <lua.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace firn::scene {

/// Metatable names of the scene's userdata.
inline constexpr const char* material_metatable = "firn.material";
inline constexpr const char* simulation_metatable = "firn.simulation";
inline constexpr const char* wall_metatable = "firn.wall";
inline constexpr const char* region_metatable = "firn.region";
inline constexpr const char* sink_metatable = "firn.sink";
inline constexpr const char* insertion_metatable = "firn.insertion";

/// A bad argument or call; lua_function() prefixes the location and the function name.
class ArgError : public Error {
 public:
  using Error::Error;
};

/// An error Lua already raised with its own location (a callback failed):
/// passed on unchanged.
class LuaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A C function that throws instead of calling lua_error.
using ThrowingFunction = int (*)(lua_State*);

/// Pushes `function` as a Lua C closure named `name` ("firn.material"): its
/// exceptions become Lua errors located at the calling line.
void push_lua_function(lua_State* L, const char* name, ThrowingFunction function);
/// Called after every function pushed by push_lua_function returns, with its
/// `results` values on top of the stack; returns how many it leaves (checkpoints).
using ReturnHook = int (*)(lua_State* L, const char* name, int results);
void set_return_hook(lua_State* L, ReturnHook hook);
/// Called before every such function runs: returns -1 to run it, or pushes its results
/// itself and returns their count (a resume answering a query from its journal).
using CallHook = int (*)(lua_State* L, const char* name);
void set_call_hook(lua_State* L, CallHook hook);

/// lua_pcall of the function below the `nargs` arguments on the stack top;
/// throws LuaError with Lua's message (which names file and line) on failure.
void protected_call(lua_State* L, int nargs, int nresults);

/// "a string", "a table", "nil": how messages name the value at `index`.
std::string describe_value(lua_State* L, int index);

/// Reads a vec3 {x, y, z} at `index`; throws ArgError naming `what`.
Vec3 read_vec3(lua_State* L, int index, const std::string& what);
void push_vec3(lua_State* L, const Vec3& v);

/// The arguments of one call, checked against the function's schema on construction:
/// unknown keys (with a suggestion), missing required keys, types, ranges and
/// choices. For a table call the table is at `index`; for a positional schema the
/// first argument is at `index`. The getters return the given value or the
/// schema's literal default.
class Args {
 public:
  Args(lua_State* L, int index, const FunctionSchema& schema);

  bool has(std::string_view key) const;
  double number(std::string_view key) const;
  std::int64_t integer(std::string_view key) const;
  bool boolean(std::string_view key) const;
  std::string string(std::string_view key) const;
  Vec3 vec3(std::string_view key) const;
  /// Index of the scene material a material key holds (the key must be given).
  int material(std::string_view key) const;
  /// The region a region key holds (the key must be given).
  PackingRegion region(std::string_view key) const;
  /// Pushes the raw value (nil when absent) for keys read by hand: functions, tables, lists.
  void push(std::string_view key) const;

  const FunctionSchema& schema() const { return schema_; }

 private:
  const KeySpec& spec(std::string_view key) const;
  void check_value(const KeySpec& key) const;  // value on the stack top
  void check_entry(const KeySpec& key, int entry) const;  // list entry on the stack top
  void check_table_keys() const;
  void check_present(const KeySpec& key) const;
  /// Pushes the given value and returns true, or returns false (nothing pushed) when absent.
  bool push_given(std::string_view key) const;

  lua_State* L_;
  int index_;
  const FunctionSchema& schema_;
};

/// The scene material index inside a material userdata at `index`, or -1 when it is not one.
int material_index_at(lua_State* L, int index);
/// The region inside a region userdata (firn.box, firn.cylinder) at `index`, or nullptr.
const PackingRegion* region_at(lua_State* L, int index);

}  // namespace firn::scene
