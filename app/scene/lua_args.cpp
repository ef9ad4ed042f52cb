#include "scene/lua_args.hpp"

#include "scene/context.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>

namespace firn::scene {

namespace {

const char return_hook_key = 0;  // their addresses key the hooks in the registry
const char call_hook_key = 0;

template <class Hook>
Hook hook_at(lua_State* L, const char* key) {
  Hook hook = nullptr;
  if (lua_rawgetp(L, LUA_REGISTRYINDEX, key) == LUA_TUSERDATA) std::memcpy(&hook, lua_touserdata(L, -1), sizeof hook);
  lua_pop(L, 1);
  return hook;
}

template <class Hook>
void set_hook_at(lua_State* L, const char* key, Hook hook) {
  std::memcpy(lua_newuserdatauv(L, sizeof hook, 0), &hook, sizeof hook);
  lua_rawsetp(L, LUA_REGISTRYINDEX, key);
}

int call_throwing_function(lua_State* L) {
  bool out_of_memory = false;
  ThrowingFunction function;
  std::memcpy(&function, lua_touserdata(L, lua_upvalueindex(2)), sizeof function);
  try {
    const char* name = lua_tostring(L, lua_upvalueindex(1));
    if (const auto before = hook_at<CallHook>(L, &call_hook_key)) {
      const int answered = before(L, name);
      if (answered >= 0) return answered;
    }
    const int results = function(L);
    const auto after = hook_at<ReturnHook>(L, &return_hook_key);
    return after ? after(L, name, results) : results;
  } catch (const LuaError& e) {
    lua_pushstring(L, e.what());
  } catch (const std::bad_alloc&) {
    out_of_memory = true;  // the message is made below, once the exception is gone and its memory free
  } catch (const std::exception& e) {
    luaL_where(L, 1);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushstring(L, ": ");
    lua_pushstring(L, e.what());
    lua_concat(L, 4);
  }
  if (out_of_memory) {
    luaL_where(L, 1);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushstring(L, ": out of memory: an allocation failed (the scene needs more memory than the machine, or the "
                      "limit set by ulimit -v, allows: use fewer or larger particles)");
    lua_concat(L, 3);
  }
  // Out of the handlers: the exception is destroyed before lua_error's longjmp.
  return lua_error(L);
}

std::string error_text(lua_State* L, int index) {
  if (const char* s = lua_tostring(L, index)) return s;
  return std::string("(error object is a ") + luaL_typename(L, index) + " value)";
}

std::string unit_suffix(const KeySpec& key) {
  return key.unit.empty() || key.unit == "-" ? "" : " " + key.unit;
}

std::string article(std::string_view type) {
  return (type.front() == 'a' || type.front() == 'i' ? "an " : "a ") + std::string(type);
}

}  // namespace

void push_lua_function(lua_State* L, const char* name, ThrowingFunction function) {
  lua_pushstring(L, name);
  std::memcpy(lua_newuserdatauv(L, sizeof function, 0), &function, sizeof function);
  lua_pushcclosure(L, call_throwing_function, 2);
}

void set_return_hook(lua_State* L, ReturnHook hook) { set_hook_at(L, &return_hook_key, hook); }

void set_call_hook(lua_State* L, CallHook hook) { set_hook_at(L, &call_hook_key, hook); }

void protected_call(lua_State* L, int nargs, int nresults) {
  if (lua_pcall(L, nargs, nresults, 0) != LUA_OK) {
    std::string message = error_text(L, -1);
    lua_pop(L, 1);
    throw LuaError(message);
  }
}

std::string describe_value(lua_State* L, int index) {
  switch (lua_type(L, index)) {
    case LUA_TNONE:
    case LUA_TNIL: return "nil";
    case LUA_TBOOLEAN: return std::string("a boolean (") + (lua_toboolean(L, index) ? "true" : "false") + ")";
    case LUA_TNUMBER: return "a number (" + format_number(lua_tonumber(L, index)) + ")";
    case LUA_TSTRING: return "a string (\"" + std::string(lua_tostring(L, index)) + "\")";
    case LUA_TTABLE: {
      const auto n = lua_rawlen(L, index);
      return n ? "a table of " + std::to_string(n) + " values" : "a table";
    }
    case LUA_TUSERDATA: {
      // Our userdata carry their metatable's __name (firn.material, ...).
      std::string name = "userdata";
      const int field = luaL_getmetafield(L, index, "__name");  // pushes nothing when absent
      if (field == LUA_TSTRING) name = lua_tostring(L, -1);
      if (field != LUA_TNIL) lua_pop(L, 1);
      return article(name);
    }
    default: return article(luaL_typename(L, index));
  }
}

Vec3 read_vec3(lua_State* L, int index, const std::string& what) {
  index = lua_absindex(L, index);
  if (lua_type(L, index) != LUA_TTABLE || lua_rawlen(L, index) != 3)
    throw ArgError(what + " must be a vec3 {x, y, z}, got " + describe_value(L, index));
  Vec3 v;
  for (int k = 0; k < 3; ++k) {
    const bool is_number = lua_rawgeti(L, index, k + 1) == LUA_TNUMBER;
    v[k] = lua_tonumber(L, -1);
    lua_pop(L, 1);
    if (!is_number || !std::isfinite(v[k]))
      throw ArgError(what + " must be a vec3 {x, y, z} of finite numbers");
  }
  return v;
}

void push_vec3(lua_State* L, const Vec3& v) {
  lua_createtable(L, 3, 0);
  for (int k = 0; k < 3; ++k) {
    lua_pushnumber(L, v[k]);
    lua_rawseti(L, -2, k + 1);
  }
}

int material_index_at(lua_State* L, int index) {
  const void* p = luaL_testudata(L, index, material_metatable);
  return p ? *static_cast<const int*>(p) : -1;
}

const PackingRegion* region_at(lua_State* L, int index) {
  return static_cast<const PackingRegion*>(luaL_testudata(L, index, region_metatable));
}

Args::Args(lua_State* L, int index, const FunctionSchema& schema)
    : L_(L), index_(lua_absindex(L, index)), schema_(schema) {
  if (schema.positional) {
    const int given = lua_gettop(L) - index_ + 1;
    if (given > static_cast<int>(schema.keys.size()))
      throw ArgError("takes " + std::to_string(schema.keys.size()) + " argument(s), got " + std::to_string(given));
    for (const auto& key : schema.keys) check_present(key);
    return;
  }
  if (lua_type(L, index_) != LUA_TTABLE)
    throw ArgError("expects a table { key = value, ... }, got " + describe_value(L, index_));
  check_table_keys();
  for (const auto& key : schema.keys) check_present(key);
}

void Args::check_table_keys() const {
  std::vector<std::string> known;
  for (const auto& k : schema_.keys) known.push_back(k.name);
  lua_pushnil(L_);
  while (lua_next(L_, index_) != 0) {
    // Never lua_tostring a key during lua_next: it would convert it in place.
    if (lua_type(L_, -2) != LUA_TSTRING)
      throw ArgError("expects named keys (key = value), got an entry without a name: " + describe_value(L_, -1));
    const std::string name = lua_tostring(L_, -2);
    if (!schema_.open_keys) {
      const KeySpec* key = schema_.find(name);
      if (!key) throw ArgError("unknown key '" + name + "'" + unknown_name_hint(name, known));
      check_value(*key);
    }
    lua_pop(L_, 1);
  }
}

void Args::check_present(const KeySpec& key) const {
  if (push_given(key.name)) {
    check_value(key);
    lua_pop(L_, 1);
  } else if (key.required()) {
    const std::string what = schema_.positional ? "argument '" : "key '";
    throw ArgError("missing required " + what + key.name + "' (" + key.meaning +
                   (key.unit.empty() || key.unit == "-" ? "" : ", " + key.unit) + ")");
  }
}

void Args::check_value(const KeySpec& key) const {
  const std::string what = (schema_.positional ? "argument '" : "key '") + key.name + "'";
  const auto wrong_type = [&](std::string_view expected) {
    const std::string unit = key.unit.empty() || key.unit == "-" ? "" : " in " + key.unit;
    return ArgError(what + " must be " + article(expected) + unit + ", got " + describe_value(L_, -1));
  };
  switch (key.type) {
    case ValueType::number:
    case ValueType::integer: {
      if (lua_type(L_, -1) != LUA_TNUMBER) throw wrong_type(type_name(key.type));
      const double x = lua_tonumber(L_, -1);
      if (key.finite && !std::isfinite(x)) throw ArgError(what + " must be a finite number, got " + format_number(x));
      if (key.type == ValueType::integer && x != std::floor(x))
        throw ArgError(what + " must be an integer, got " + format_number(x));
      if (!key.range.empty() && !key.range.contains(x))  // an unbounded key takes NaN when it takes non-finite values
        throw ArgError(what + " must be " + key.range.text() + ", got " + format_number(x) + unit_suffix(key));
      if (!key.physical.empty() && !key.physical.contains(x)) {
        SceneContext& context = SceneContext::of(L_);
        const std::string beyond = what + " = " + format_number(x) + unit_suffix(key) + " is beyond the physical bounds " +
                                   key.physical.text() + " (" + key.meaning + ")";
        if (!context.options.force) throw ArgError(beyond + ": is a unit off? firn run --force runs it anyway");
        context.warnings << "firn: warning: " << schema_.name << ": " << beyond << ", run anyway (--force)\n";
      }
      break;
    }
    case ValueType::string: {
      if (lua_type(L_, -1) != LUA_TSTRING) throw wrong_type("string");
      const std::string s = lua_tostring(L_, -1);
      if (!key.choices.empty() && std::find(key.choices.begin(), key.choices.end(), s) == key.choices.end())
        throw ArgError(what + ": unknown value '" + s + "'" + unknown_name_hint(s, key.choices));
      break;
    }
    case ValueType::boolean:
      if (lua_type(L_, -1) != LUA_TBOOLEAN) throw wrong_type("boolean");
      break;
    case ValueType::vec3: read_vec3(L_, -1, what); break;
    case ValueType::function:
      if (lua_type(L_, -1) != LUA_TFUNCTION) throw wrong_type("function");
      break;
    case ValueType::table:
      if (lua_type(L_, -1) != LUA_TTABLE) throw wrong_type("table");
      break;
    case ValueType::material:
      if (material_index_at(L_, -1) < 0)
        throw ArgError(what + " must be a material (made by firn.material), got " + describe_value(L_, -1));
      break;
    case ValueType::region:
      if (!region_at(L_, -1))
        throw ArgError(what + " must be a region (made by firn.box, firn.cylinder or firn.mesh_region), got " + describe_value(L_, -1));
      break;
    case ValueType::list: {
      if (lua_type(L_, -1) != LUA_TTABLE) throw wrong_type("list");
      const auto n = static_cast<int>(lua_rawlen(L_, -1));
      for (int entry = 1; entry <= n; ++entry) {
        lua_rawgeti(L_, -1, entry);
        check_entry(key, entry);
        lua_pop(L_, 1);
      }
      break;
    }
    case ValueType::any: break;
  }
}

void Args::check_entry(const KeySpec& key, int entry) const {
  const std::string what = "key '" + key.name + "' entry " + std::to_string(entry);
  switch (key.element) {
    case ValueType::vec3: read_vec3(L_, -1, what); break;
    case ValueType::string: {
      if (lua_type(L_, -1) != LUA_TSTRING) throw ArgError(what + " must be a string, got " + describe_value(L_, -1));
      const std::string s = lua_tostring(L_, -1);
      if (!key.choices.empty() && std::find(key.choices.begin(), key.choices.end(), s) == key.choices.end())
        throw ArgError(what + ": unknown value '" + s + "'" + unknown_name_hint(s, key.choices));
      break;
    }
    default: break;  // mixed entries (record columns) are checked by their binding
  }
}

const KeySpec& Args::spec(std::string_view key) const {
  const KeySpec* k = schema_.find(key);
  if (!k) throw std::logic_error(schema_.name + ": binding reads key '" + std::string(key) + "' not in the schema");
  return *k;
}

bool Args::push_given(std::string_view key) const {
  if (schema_.positional) {
    const auto& keys = schema_.keys;
    const auto position = std::find_if(keys.begin(), keys.end(), [&](const KeySpec& k) { return k.name == key; });
    const int index = index_ + static_cast<int>(position - keys.begin());
    if (position == keys.end() || index > lua_gettop(L_) || lua_isnil(L_, index)) return false;
    lua_pushvalue(L_, index);
    return true;
  }
  lua_pushlstring(L_, key.data(), key.size());
  if (lua_rawget(L_, index_) == LUA_TNIL) {
    lua_pop(L_, 1);
    return false;
  }
  return true;
}

bool Args::has(std::string_view key) const {
  spec(key);
  if (!push_given(key)) return false;
  lua_pop(L_, 1);
  return true;
}

double Args::number(std::string_view key) const {
  const KeySpec& k = spec(key);
  if (!push_given(key)) return default_number(k);
  const double x = lua_tonumber(L_, -1);
  lua_pop(L_, 1);
  return x;
}

std::int64_t Args::integer(std::string_view key) const {
  const KeySpec& k = spec(key);
  if (!push_given(key)) return default_integer(k);
  // check_value accepted only integral values, stored as integer or float.
  const auto x = static_cast<std::int64_t>(lua_tonumber(L_, -1));
  lua_pop(L_, 1);
  return x;
}

bool Args::boolean(std::string_view key) const {
  const KeySpec& k = spec(key);
  if (!push_given(key)) return default_boolean(k);
  const bool b = lua_toboolean(L_, -1);
  lua_pop(L_, 1);
  return b;
}

std::string Args::string(std::string_view key) const {
  const KeySpec& k = spec(key);
  if (!push_given(key)) return default_string(k);
  std::string s = lua_tostring(L_, -1);
  lua_pop(L_, 1);
  return s;
}

Vec3 Args::vec3(std::string_view key) const {
  const KeySpec& k = spec(key);
  if (!push_given(key)) {
    const auto v = default_vec3(k);
    return Vec3(v[0], v[1], v[2]);
  }
  const Vec3 v = read_vec3(L_, -1, "key '" + k.name + "'");
  lua_pop(L_, 1);
  return v;
}

int Args::material(std::string_view key) const {
  spec(key);
  if (!push_given(key)) throw std::logic_error(schema_.name + ": material key '" + std::string(key) + "' not given");
  const int index = material_index_at(L_, -1);
  lua_pop(L_, 1);
  return index;
}

PackingRegion Args::region(std::string_view key) const {
  spec(key);
  if (!push_given(key)) throw std::logic_error(schema_.name + ": region key '" + std::string(key) + "' not given");
  const PackingRegion region = *region_at(L_, -1);  // check_value accepted only regions
  lua_pop(L_, 1);
  return region;
}

void Args::push(std::string_view key) const {
  spec(key);
  if (!push_given(key)) lua_pushnil(L_);
}

}  // namespace firn::scene
