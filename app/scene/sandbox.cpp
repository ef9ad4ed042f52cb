#include "scene/sandbox.hpp"

#include <stdexcept>
#include <system_error>

namespace firn::scene {

namespace {

namespace fs = std::filesystem;

/// Whether `path` lies below `dir` (both absolute and canonical).
bool below(const fs::path& path, const fs::path& dir) {
  auto p = path.begin();
  for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
    if (d->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *d) return false;
  }
  return true;
}

fs::path canonical_form(const fs::path& path) {
  std::error_code error;
  fs::path absolute = fs::absolute(path, error);
  if (error) return path;
  fs::path canonical = fs::weakly_canonical(absolute, error);
  return error ? absolute.lexically_normal() : canonical;
}

/// allowed(path, writing): true, or false and the reason. Upvalues: the folders the scene may write
/// below, those it may also read below (lists of strings), and whether it may read anywhere.
int file_allowed(lua_State* L) {
  const char* text = luaL_checkstring(L, 1);
  const bool writing = lua_toboolean(L, 2);
  if (!writing && lua_toboolean(L, lua_upvalueindex(3))) {
    lua_pushboolean(L, 1);
    return 1;
  }
  const fs::path path = canonical_form(text);
  std::string list;
  for (int upvalue = 1; upvalue <= (writing ? 1 : 2); ++upvalue) {
    const lua_Integer count = luaL_len(L, lua_upvalueindex(upvalue));
    for (lua_Integer k = 1; k <= count; ++k) {
      lua_rawgeti(L, lua_upvalueindex(upvalue), k);
      const fs::path dir = lua_tostring(L, -1);
      lua_pop(L, 1);
      if (!list.empty()) list += ", ";
      list += dir.string();
      if (below(path, dir)) {
        lua_pushboolean(L, 1);
        return 1;
      }
    }
  }
  std::string message = "'";
  message += text;
  message += writing ? "' is outside the folders a restricted scene may write to (" :
                       "' is outside the folders a restricted scene may read (";
  message += list;
  message += ")";
  lua_pushboolean(L, 0);
  lua_pushstring(L, message.c_str());
  return 2;
}

/// The folders as a Lua list of canonical paths, pushed.
void push_folders(lua_State* L, const std::vector<fs::path>& folders) {
  lua_createtable(L, static_cast<int>(folders.size()), 0);
  for (std::size_t k = 0; k < folders.size(); ++k) {
    lua_pushstring(L, canonical_form(folders[k]).string().c_str());
    lua_rawseti(L, -2, static_cast<lua_Integer>(k + 1));
  }
}

// Runs with (allowed, why) as its arguments, the standard libraries open.
constexpr const char* restrict_chunk = R"lua(
local allowed, why = ...
local function refused(name)
  return function()
    error(name .. " is not available: " .. why .. " runs a scene without os.execute, io.popen, "
          .. "package.loadlib and the debug library (docs/scenes.md, \"A scene is a program\")", 2)
  end
end
local function guard(path, what, mode)
  if type(path) ~= "string" then return end  -- the original function says what is wrong
  local writing = type(mode) == "string" and mode:find("[wa+]") ~= nil
  local ok, reason = allowed(path, writing)
  if not ok then error(what .. ": " .. reason .. " (" .. why .. ")", 3) end
end
local open, lines, input, output = io.open, io.lines, io.input, io.output
local dofile_, loadfile_, load_ = dofile, loadfile, load
io.open = function(path, mode, ...) guard(path, "io.open", mode) return open(path, mode, ...) end
io.lines = function(path, ...) if path ~= nil then guard(path, "io.lines") end return lines(path, ...) end
io.input = function(file) guard(file, "io.input") return input(file) end
io.output = function(file) guard(file, "io.output", "w") return output(file) end
io.popen = refused("io.popen")
dofile = function(path)
  if path == nil then error("dofile: standard input is not available (" .. why .. ")", 2) end
  guard(path, "dofile")
  return dofile_(path)
end
loadfile = function(path, mode, ...)
  if path == nil then error("loadfile: standard input is not available (" .. why .. ")", 2) end
  guard(path, "loadfile")
  return loadfile_(path, "t", ...)
end
load = function(chunk, name, mode, ...) return load_(chunk, name, "t", ...) end
for _, name in ipairs { "execute", "exit", "remove", "rename", "getenv", "tmpname", "setlocale" } do
  os[name] = refused("os." .. name)
end
package.loadlib = refused("package.loadlib")
package.cpath = ""
-- Keep the searchers of preloaded and Lua modules; drop those of C modules.
package.searchers[3], package.searchers[4] = nil, nil
local getinfo, traceback = debug.getinfo, debug.traceback
debug = setmetatable({ getinfo = getinfo, traceback = traceback }, {
  __index = function(_, key) return refused("debug." .. tostring(key)) end })
package.loaded.debug, package.loaded.os, package.loaded.io = debug, os, io
)lua";

}  // namespace

void sandbox_lua(lua_State* L, const SandboxFolders& folders, const std::string& why) {
  if (luaL_loadbufferx(L, restrict_chunk, std::char_traits<char>::length(restrict_chunk), "=sandbox", "t") != LUA_OK)
    throw std::runtime_error(std::string("sandbox: ") + lua_tostring(L, -1));
  push_folders(L, folders.write);
  push_folders(L, folders.read);
  lua_pushboolean(L, folders.read_anywhere);
  lua_pushcclosure(L, file_allowed, 3);
  lua_pushstring(L, why.c_str());
  if (lua_pcall(L, 2, 0, 0) != LUA_OK) throw std::runtime_error(std::string("sandbox: ") + lua_tostring(L, -1));
}

}  // namespace firn::scene
