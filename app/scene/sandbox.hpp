#pragma once
// A scene is a Lua program. `firn check` and `firn run --sandbox` run it restricted: no os.execute,
// os.exit, os.remove, os.rename, os.getenv or os.tmpname (os keeps its clocks), no io.popen, no
// package.loadlib or C modules, debug only as getinfo and traceback, `load` and `loadfile` of text
// chunks only (a crafted binary chunk can break the Lua machine), and files opened from Lua
// (io.open, io.lines, io.input, io.output, dofile, loadfile) only below the allowed folders.
#include <lua.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace firn::scene {

/// Which files the scene's Lua may open (each folder made absolute and canonical): for writing
/// below `write`; for reading below `write` and `read`, or anywhere with `read_anywhere`.
struct SandboxFolders {
  std::vector<std::filesystem::path> write, read;
  bool read_anywhere = false;
};

/// Restricts the Lua state L (with its standard libraries open) as above; `why` names the mode
/// in messages ("firn check", "firn run --sandbox").
void sandbox_lua(lua_State* L, const SandboxFolders& folders, const std::string& why);

}  // namespace firn::scene
