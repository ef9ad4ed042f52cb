// Checkpoints and resume: the journal, the Lua values it holds, and the
// checkpoint file (see checkpoint.hpp for the design).
#include "scene/checkpoint.hpp"

#include "scene/binding_util.hpp"
#include "scene/checkpoint_ranks.hpp"

#include <firn/io.hpp>

#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <unistd.h>

namespace firn::scene {

namespace fs = std::filesystem;

namespace {

constexpr const char* file_name = checkpoint_file_name;
constexpr std::uint32_t format_version = 6;  // 2: sections with checksums, input files; 3: sinks, removals;
                                             // 4: each rank's share over MPI ranks; 5: the walls' series;
                                             // 6: the potential of periodic wraps
// particle_entry: a sim:particle call, its result as 10 numbers (81 bytes, not the 294 of a
// generic entry): a script that reads every sphere between runs grows the journal by that.
enum Entry : std::uint8_t { call_entry = 1, run_end_entry = 2, particle_entry = 3 };

// Registry keys (their addresses): library tables and functions the snapshots leave
// alone, and the names of the globals that exist before the script runs.
const char excluded_key = 0, baseline_key = 0;

// ------------------------------------------------------------- Lua values

enum Tag : std::uint8_t { nil_tag, false_tag, true_tag, integer_tag, float_tag, string_tag, table_tag, table_ref_tag,
                          function_tag, function_ref_tag, keep_tag, end_tag };

bool in_registry_set(lua_State* L, const char* key, int index) {
  index = lua_absindex(L, index);
  lua_rawgetp(L, LUA_REGISTRYINDEX, key);
  lua_pushvalue(L, index);
  lua_rawget(L, -2);
  const bool in = lua_toboolean(L, -1);
  lua_pop(L, 2);
  return in;
}

bool plain_key(lua_State* L, int index) {
  const int t = lua_type(L, index);
  return t == LUA_TSTRING || t == LUA_TNUMBER || t == LUA_TBOOLEAN;
}

/// Writes Lua values: plain data exactly, tables by content, Lua functions by their
/// upvalues; userdata, C functions and library tables as "keep what is there".
/// A table or function met again is written as a reference to its first visit.
class LuaWriter {
 public:
  LuaWriter(lua_State* L, StateWriter& out) : L_(L), out_(out) {
    lua_newtable(L);
    ids_ = lua_gettop(L);
  }
  ~LuaWriter() { lua_remove(L_, ids_); }

  void value(int index) {
    index = lua_absindex(L_, index);
    luaL_checkstack(L_, 8, "checkpoint");
    switch (lua_type(L_, index)) {
      case LUA_TNONE:
      case LUA_TNIL: out_.value<std::uint8_t>(nil_tag); return;
      case LUA_TBOOLEAN: out_.value<std::uint8_t>(lua_toboolean(L_, index) ? true_tag : false_tag); return;
      case LUA_TNUMBER:
        if (lua_isinteger(L_, index)) {
          out_.value<std::uint8_t>(integer_tag);
          out_.value<std::int64_t>(lua_tointeger(L_, index));
        } else {
          out_.value<std::uint8_t>(float_tag);
          out_.value<double>(lua_tonumber(L_, index));
        }
        return;
      case LUA_TSTRING: {
        std::size_t n = 0;
        const char* s = lua_tolstring(L_, index, &n);
        out_.value<std::uint8_t>(string_tag);
        out_.text(std::string_view(s, n));
        return;
      }
      case LUA_TTABLE:
      case LUA_TFUNCTION: break;
      default: out_.value<std::uint8_t>(keep_tag); return;
    }
    const bool table = lua_type(L_, index) == LUA_TTABLE;
    if (lua_iscfunction(L_, index) || in_registry_set(L_, &excluded_key, index)) {
      out_.value<std::uint8_t>(keep_tag);
      return;
    }
    lua_pushvalue(L_, index);
    if (lua_rawget(L_, ids_) == LUA_TNUMBER) {
      out_.value<std::uint8_t>(table ? table_ref_tag : function_ref_tag);
      out_.value<std::uint32_t>(static_cast<std::uint32_t>(lua_tointeger(L_, -1)));
      lua_pop(L_, 1);
      return;
    }
    lua_pop(L_, 1);
    const std::uint32_t id = next_id_++;
    lua_pushvalue(L_, index);
    lua_pushinteger(L_, id);
    lua_rawset(L_, ids_);
    out_.value<std::uint8_t>(table ? table_tag : function_tag);
    out_.value<std::uint32_t>(id);
    if (table) {
      lua_pushnil(L_);
      while (lua_next(L_, index)) {
        if (plain_key(L_, -2)) {
          value(-2);
          value(-1);
        }
        lua_pop(L_, 1);
      }
      out_.value<std::uint8_t>(end_tag);
      return;
    }
    std::uint32_t count = 0;
    while (lua_getupvalue(L_, index, static_cast<int>(count) + 1)) {
      lua_pop(L_, 1);
      ++count;
    }
    out_.value<std::uint32_t>(count);
    for (std::uint32_t k = 1; k <= count; ++k) {
      out_.text(lua_getupvalue(L_, index, static_cast<int>(k)));
      value(-1);
      lua_pop(L_, 1);
    }
  }

 private:
  lua_State* L_;
  StateWriter& out_;
  int ids_;
  std::uint32_t next_id_ = 0;
};

/// Reads what LuaWriter wrote and pushes it, reusing in place the table or function
/// that holds the same place now (`existing`, an absolute index, 0 for none), so that
/// everything else that refers to it sees the restored content.
class LuaReader {
 public:
  LuaReader(lua_State* L, StateReader& in) : L_(L), in_(in) {
    lua_newtable(L);
    ids_ = lua_gettop(L);
  }
  ~LuaReader() { lua_remove(L_, ids_); }

  void value(int existing) { tagged(in_.value<std::uint8_t>(), existing); }

  void tagged(std::uint8_t tag, int existing) {
    luaL_checkstack(L_, 12, "checkpoint");
    switch (tag) {
      case nil_tag: lua_pushnil(L_); return;
      case false_tag: lua_pushboolean(L_, 0); return;
      case true_tag: lua_pushboolean(L_, 1); return;
      case integer_tag: lua_pushinteger(L_, in_.value<std::int64_t>()); return;
      case float_tag: lua_pushnumber(L_, in_.value<double>()); return;
      case string_tag: {
        const std::string s = in_.text();
        lua_pushlstring(L_, s.data(), s.size());
        return;
      }
      case keep_tag:
        if (existing) lua_pushvalue(L_, existing);
        else lua_pushnil(L_);
        return;
      case table_ref_tag:
      case function_ref_tag: lua_rawgeti(L_, ids_, in_.value<std::uint32_t>() + 1); return;
      case table_tag: table(existing); return;
      case function_tag: function(existing); return;
      default: in_.fail("an unknown value tag " + std::to_string(tag));
    }
  }

 private:
  void table(int existing) {
    const std::uint32_t id = in_.value<std::uint32_t>();
    const bool reuse = existing && lua_type(L_, existing) == LUA_TTABLE && !in_registry_set(L_, &excluded_key, existing);
    if (reuse) lua_pushvalue(L_, existing);
    else lua_newtable(L_);
    const int t = lua_gettop(L_);
    lua_pushvalue(L_, t);
    lua_rawseti(L_, ids_, id + 1);
    lua_newtable(L_);
    const int seen = lua_gettop(L_);
    for (std::uint8_t tag; (tag = in_.value<std::uint8_t>()) != end_tag;) {
      tagged(tag, 0);  // the key
      const int key = lua_gettop(L_);
      lua_pushvalue(L_, key);
      lua_rawget(L_, t);
      value(lua_gettop(L_));
      lua_pushvalue(L_, key);
      lua_insert(L_, -2);
      lua_rawset(L_, t);  // t[key] = the restored value
      lua_pop(L_, 1);     // what was there
      lua_pushboolean(L_, 1);
      lua_rawset(L_, seen);  // seen[key] = true, pops the key
    }
    if (reuse) {  // keys the run added since: gone in the run being restored
      lua_newtable(L_);
      const int stale = lua_gettop(L_);
      lua_Integer count = 0;
      lua_pushnil(L_);
      while (lua_next(L_, t)) {
        lua_pop(L_, 1);
        if (!plain_key(L_, -1)) continue;
        lua_pushvalue(L_, -1);
        if (lua_rawget(L_, seen) == LUA_TNIL) {
          lua_pushvalue(L_, -2);
          lua_rawseti(L_, stale, ++count);
        }
        lua_pop(L_, 1);
      }
      for (lua_Integer k = 1; k <= count; ++k) {
        lua_rawgeti(L_, stale, k);
        lua_pushnil(L_);
        lua_rawset(L_, t);
      }
      lua_pop(L_, 1);
    }
    lua_pop(L_, 1);  // seen; t stays on top
  }

  void function(int existing) {
    const std::uint32_t id = in_.value<std::uint32_t>();
    const std::uint32_t count = in_.value<std::uint32_t>();
    const bool usable = existing && lua_type(L_, existing) == LUA_TFUNCTION && !lua_iscfunction(L_, existing);
    if (existing) lua_pushvalue(L_, existing);
    else lua_pushnil(L_);
    const int f = lua_gettop(L_);
    lua_pushvalue(L_, f);
    lua_rawseti(L_, ids_, id + 1);  // before the upvalues: a function may refer to itself
    for (std::uint32_t k = 1; k <= count; ++k) {
      const std::string name = in_.text();
      const char* now = usable ? lua_getupvalue(L_, f, static_cast<int>(k)) : nullptr;
      if (now && name == now) {
        value(lua_gettop(L_));
        lua_setupvalue(L_, f, static_cast<int>(k));
        lua_pop(L_, 1);
      } else {
        if (now) lua_pop(L_, 1);
        value(0);
        lua_pop(L_, 1);
      }
    }
  }

  lua_State* L_;
  StateReader& in_;
  int ids_;
};

std::string frame_signature(const lua_Debug& ar) {
  return std::string(ar.short_src) + ":" + std::to_string(ar.linedefined);
}

/// Stack levels of the Lua functions now running (C functions hold no script values).
std::vector<int> lua_levels(lua_State* L) {
  std::vector<int> levels;
  lua_Debug ar;
  for (int level = 0; lua_getstack(L, level, &ar); ++level) {
    lua_getinfo(L, "S", &ar);
    if (std::string_view(ar.what) != "C") levels.push_back(level);
  }
  return levels;
}

std::uint64_t file_hash(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return std::hash<std::string>{}(content.str());
}

}  // namespace

std::string read_checkpoint_file(const fs::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError("--resume: cannot read " + path.string() + what);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

namespace {

std::string current_dir() {
  std::error_code error;
  return fs::current_path(error).string();
}

// ------------------------------------------------- events and output

void write_frames(StateWriter& out, const io::PvdIndex::Frames& frames) {
  out.value<std::uint64_t>(frames.size());
  for (const auto& [time, file] : frames) {
    out.value(time);
    out.text(file);
  }
}

io::PvdIndex::Frames read_frames(StateReader& in) {
  io::PvdIndex::Frames frames(in.value<std::uint64_t>());
  for (auto& [time, file] : frames) {
    in.value(time);
    file = in.text();
  }
  return frames;
}

// A series: its index, and the frames written (over MPI ranks a rank other than 0 writes pieces
// without an index).
template <class Writer>
void write_series(StateWriter& out, const std::unique_ptr<Writer>& writer) {
  out.value<std::uint8_t>(writer ? 1 : 0);
  if (!writer) return;
  write_frames(out, writer->index().frames());
  out.value<std::uint64_t>(writer->frames());
}

/// make(frames written) makes the writer. `writes_index`: false on an MPI rank other than 0, which
/// writes its pieces only (rewriting the .pvd there too would race rank 0's).
template <class Writer, class Make>
void read_series(StateReader& in, std::unique_ptr<Writer>& writer, Make make, bool writes_index = true) {
  if (!in.value<std::uint8_t>()) {
    writer.reset();
    return;
  }
  auto frames = read_frames(in);
  writer = make(static_cast<std::size_t>(in.value<std::uint64_t>()));
  if (writes_index) writer->index().replace(std::move(frames));
}

void write_scene_sim(StateWriter& out, const SceneSim& sim) {
  out.tag("scene simulation");
  out.value(sim.runs);
  out.value(sim.prepared_set_up());
  out.value<std::uint64_t>(sim.records.size());
  for (const Record& record : sim.records) {
    out.value(record.schedule.next());
    out.value<std::uint8_t>(record.table ? 1 : 0);
    if (record.table) {
      out.value<std::uint64_t>(record.table->rows());
      for (const auto& row : record.table->data()) out.array(row);
    }
    for (const RecordColumn& column : record.columns) out.value(column.last_row);
  }
  out.value<std::uint64_t>(sim.callbacks.size());
  for (const Callback& callback : sim.callbacks) out.value(callback.schedule.next());
  out.value<std::uint8_t>(sim.output ? 1 : 0);
  if (sim.output) {
    out.value(sim.output->schedule.next());
    write_series(out, sim.output->writer);
    write_series(out, sim.output->bond_writer);
    out.value<std::uint64_t>(sim.output->tool_writers.size());
    for (const auto& writer : sim.output->tool_writers) write_series(out, writer);
    write_series(out, sim.output->wall_writer);
  }
  out.array(sim.tool_marks);
}

void read_scene_sim(StateReader& in, SceneSim& sim) {
  in.tag("scene simulation");
  in.value(sim.runs);
  sim.restore_prepared_set_up(in.value<std::array<std::int64_t, 4>>());
  auto expect = [&](std::uint64_t saved, std::size_t here, const std::string& what) {
    if (saved != here)
      throw SceneError("cannot resume: simulation " + std::to_string(sim.number) + " has " + std::to_string(here) +
                       " " + what + " but had " + std::to_string(saved) +
                       " when the checkpoint was written (events declared inside callbacks cannot be resumed)");
  };
  expect(in.value<std::uint64_t>(), sim.records.size(), "records");
  for (Record& record : sim.records) {
    record.schedule.set_next(in.value<std::int64_t>());
    record.table.reset();
    if (in.value<std::uint8_t>()) {
      std::vector<std::string> names;
      for (const auto& column : record.columns) names.push_back(column.name);
      record.table = std::make_unique<io::CsvTable>(prepared_output_dir(sim) / record.file, std::move(names));
      const auto rows = in.value<std::uint64_t>();
      std::vector<double> row;
      for (std::uint64_t k = 0; k < rows; ++k) {
        in.array(row);
        record.table->append(row);
      }
      record.table->flush();  // the rows after the checkpoint are gone from the file too
    }
    for (RecordColumn& column : record.columns) in.value(column.last_row);
  }
  expect(in.value<std::uint64_t>(), sim.callbacks.size(), "callbacks");
  for (Callback& callback : sim.callbacks) callback.schedule.set_next(in.value<std::int64_t>());
  const bool had_output = in.value<std::uint8_t>() != 0;
  if (had_output != sim.output.has_value())
    throw SceneError("cannot resume: simulation " + std::to_string(sim.number) + " declares its output differently");
  if (sim.output) {
    ParticleOutput& output = *sim.output;
    output.schedule.set_next(in.value<std::int64_t>());
    const fs::path dir = prepared_output_dir(sim);
    // Over MPI ranks each rank writes its piece of a frame (run_loop.cpp), rank 0 the .pvd.
    const int rank = sim.simulation->rank(), ranks = sim.simulation->ranks();
    read_series(in, output.writer, [&](std::size_t frames) {
      auto writer = std::make_unique<io::ParticleSeriesWriter>(dir, "particles", output.fields);
      writer->set_piece(rank, ranks, frames);
      return writer;
    }, rank == 0);
    read_series(in, output.bond_writer, [&](std::size_t frames) {
      auto writer = std::make_unique<io::BondSeriesWriter>(dir, "bonds");
      writer->set_piece(rank, ranks, frames);
      return writer;
    }, rank == 0);
    output.tool_writers.resize(in.value<std::uint64_t>());
    const auto& tools = sim.simulation->tools();
    if (output.tool_writers.size() > tools.size()) in.fail("more tool series than tools");
    for (std::size_t t = 0; t < output.tool_writers.size(); ++t)
      read_series(in, output.tool_writers[t], [&](std::size_t) { return std::make_unique<io::ToolSeriesWriter>(dir, tools[t].name); });
    read_series(in, output.wall_writer, [&](std::size_t) { return std::make_unique<io::WallSeriesWriter>(dir); });
  }
  in.array(sim.tool_marks);
}

}  // namespace

// ---------------------------------------------------------- Checkpoints

struct Checkpoints::Loaded {
  fs::path file;
  std::string bytes;      ///< the whole checkpoint file
  std::string journal;    ///< its journal
  std::unique_ptr<StateReader> replay;  ///< over `journal`
  std::unique_ptr<StateReader> rest;    ///< over `bytes`, after the journal
};

Checkpoints::Checkpoints(SceneContext& context)
    : context_(context),
      mode_(context.options.check_only ? Mode::off : Mode::record),
      last_written_(std::chrono::steady_clock::now()) {
  seed(0);
}

Checkpoints::~Checkpoints() = default;

fs::path Checkpoints::file() const {
  const fs::path& dir = context_.options.out_dir;
  return (dir.empty() ? fs::path("out") / context_.stem : dir) / file_name;
}

bool Checkpoints::script_outside_runs() const {
  for (const auto& sim : context_.sims)
    if (sim.running) return false;
  return true;
}

// ------------------------------------------------------------ random

void Checkpoints::seed(std::uint64_t n) {
  // As Lua 5.4's math.randomseed(n): the same numbers for the same seed.
  state_[0] = n;
  state_[1] = 0xff;
  state_[2] = 0;
  state_[3] = 0;
  for (int k = 0; k < 16; ++k) next_random();
}

std::uint64_t Checkpoints::next_random() {
  auto rotl = [](std::uint64_t x, int n) { return (x << n) | (x >> (64 - n)); };
  const std::uint64_t s0 = state_[0], s1 = state_[1], s2 = state_[2] ^ s0, s3 = state_[3] ^ s1;
  const std::uint64_t result = rotl(s1 * 5, 7) * 9;
  state_[0] = s0 ^ s3;
  state_[1] = s1 ^ s2;
  state_[2] = s2 ^ (s1 << 17);
  state_[3] = rotl(s3, 45);
  return result;
}

int checkpoint_random(lua_State* L) {
  Checkpoints& self = *SceneContext::of(L).checkpoints;
  const std::uint64_t r = self.next_random();
  const int given = lua_gettop(L);
  if (given == 0) {
    lua_pushnumber(L, static_cast<double>(r >> 11) * 0x1.0p-53);
    return 1;
  }
  auto integer = [&](int index) {
    if (!lua_isinteger(L, index)) {
      lua_Number x = lua_tonumber(L, index);
      if (lua_type(L, index) != LUA_TNUMBER || x != static_cast<lua_Number>(static_cast<lua_Integer>(x)))
        throw ArgError("argument " + std::to_string(index) + " must be an integer, got " + describe_value(L, index));
      return static_cast<lua_Integer>(x);
    }
    return lua_tointeger(L, index);
  };
  lua_Integer low = 1, up;
  if (given == 1) {
    up = integer(1);
    if (up == 0) {  // math.random(0): all bits random
      lua_pushinteger(L, static_cast<lua_Integer>(r));
      return 1;
    }
  } else {
    low = integer(1);
    up = integer(2);
  }
  if (low > up) throw ArgError("interval is empty");
  // Lua 5.4's projection into [0, n]: mask to the next 2^b - 1, reject above n.
  const std::uint64_t n = static_cast<std::uint64_t>(up) - static_cast<std::uint64_t>(low);
  std::uint64_t ran = r;
  if ((n & (n + 1)) == 0) {
    ran &= n;
  } else {
    std::uint64_t lim = n;
    for (int shift : {1, 2, 4, 8, 16, 32}) lim |= lim >> shift;
    while ((ran &= lim) > n) ran = self.next_random();
  }
  lua_pushinteger(L, static_cast<lua_Integer>(ran + static_cast<std::uint64_t>(low)));
  return 1;
}

int checkpoint_randomseed(lua_State* L) {
  Checkpoints& self = *SceneContext::of(L).checkpoints;
  std::uint64_t n = 0;
  if (lua_gettop(L) == 0) {
    n = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  } else if (lua_isinteger(L, 1)) {
    n = static_cast<std::uint64_t>(lua_tointeger(L, 1));
  } else if (lua_type(L, 1) == LUA_TNUMBER) {
    n = static_cast<std::uint64_t>(static_cast<lua_Integer>(lua_tonumber(L, 1)));
  } else {
    throw ArgError("the seed must be a number, got " + describe_value(L, 1));
  }
  self.seed(n);
  lua_pushinteger(L, static_cast<lua_Integer>(n));
  return 1;
}

void Checkpoints::install_random(lua_State* L) {
  lua_getglobal(L, "math");
  push_lua_function(L, "math.random", checkpoint_random);
  lua_setfield(L, -2, "random");
  push_lua_function(L, "math.randomseed", checkpoint_randomseed);
  lua_setfield(L, -2, "randomseed");
  lua_pop(L, 1);
}

void Checkpoints::note_baseline(lua_State* L) {
  lua_newtable(L);  // excluded
  lua_newtable(L);  // baseline names
  lua_pushglobaltable(L);
  lua_pushvalue(L, -1);
  lua_pushboolean(L, 1);
  lua_rawset(L, -5);  // the globals table itself
  lua_pushnil(L);
  while (lua_next(L, -2)) {
    if (lua_type(L, -1) == LUA_TTABLE || lua_type(L, -1) == LUA_TFUNCTION) {
      lua_pushvalue(L, -1);
      lua_pushboolean(L, 1);
      lua_rawset(L, -7);
    }
    lua_pop(L, 1);
    lua_pushvalue(L, -1);
    lua_pushboolean(L, 1);
    lua_rawset(L, -5);
  }
  lua_pop(L, 1);
  lua_rawsetp(L, LUA_REGISTRYINDEX, &baseline_key);
  lua_rawsetp(L, LUA_REGISTRYINDEX, &excluded_key);
}

// ----------------------------------------------------- the script's values

void Checkpoints::write_lua_state(lua_State* L, StateWriter& out) {
  out.tag("lua");
  LuaWriter writer(L, out);
  const std::vector<int> levels = lua_levels(L);
  out.value<std::uint32_t>(static_cast<std::uint32_t>(levels.size()));
  for (int level : levels) {
    lua_Debug ar;
    lua_getstack(L, level, &ar);
    lua_getinfo(L, "Sf", &ar);
    out.text(frame_signature(ar));
    writer.value(-1);  // the function: its upvalues
    lua_pop(L, 1);
    for (int n = 1;; ++n) {
      const char* name = lua_getlocal(L, &ar, n);
      if (!name) break;
      if (name[0] != '(') {  // "(temporary)", "(for state)": the replay has the same
        out.value<std::uint8_t>(1);
        out.value<std::int32_t>(n);
        out.text(name);
        writer.value(-1);
      }
      lua_pop(L, 1);
    }
    out.value<std::uint8_t>(0);
  }
  // The script's own globals.
  lua_pushglobaltable(L);
  const int globals = lua_gettop(L);
  lua_pushnil(L);
  while (lua_next(L, globals)) {
    if (lua_type(L, -2) == LUA_TSTRING && !in_registry_set(L, &baseline_key, -2)) {
      out.value<std::uint8_t>(1);
      out.text(lua_tostring(L, -2));
      writer.value(-1);
    }
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  out.value<std::uint8_t>(0);
  // Callbacks and record columns: their upvalues.
  for (const SceneSim& sim : context_.sims) {
    out.value<std::uint64_t>(sim.callbacks.size());
    for (const Callback& callback : sim.callbacks) {
      lua_rawgeti(L, LUA_REGISTRYINDEX, callback.function_ref);
      writer.value(-1);
      lua_pop(L, 1);
    }
    out.value<std::uint64_t>(sim.records.size());
    for (const Record& record : sim.records)
      for (const RecordColumn& column : record.columns)
        if (column.function_ref != LUA_NOREF) {
          lua_rawgeti(L, LUA_REGISTRYINDEX, column.function_ref);
          writer.value(-1);
          lua_pop(L, 1);
        }
  }
  for (std::uint64_t s : state_) out.value(s);
}

void Checkpoints::read_lua_state(lua_State* L, StateReader& in) {
  auto differs = [&](const std::string& what) {
    throw SceneError("cannot resume: " + what +
                     " than in the run that wrote the checkpoint (was the scene or a file it reads changed?)");
  };
  in.tag("lua");
  LuaReader reader(L, in);
  const std::vector<int> levels = lua_levels(L);
  if (in.value<std::uint32_t>() != levels.size()) differs("the scene is in other functions at this sim:run");
  for (int level : levels) {
    lua_Debug ar;
    lua_getstack(L, level, &ar);
    lua_getinfo(L, "Sf", &ar);
    const std::string signature = in.text();
    if (signature != frame_signature(ar)) differs("the scene is in " + frame_signature(ar) + " rather than " + signature);
    reader.value(lua_gettop(L));
    lua_pop(L, 2);
    while (in.value<std::uint8_t>()) {
      const auto n = in.value<std::int32_t>();
      const std::string name = in.text();
      const char* here = lua_getlocal(L, &ar, n);
      if (!here || name != here) differs("the local variables at " + signature + " are other");
      reader.value(lua_gettop(L));
      lua_setlocal(L, &ar, n);
      lua_pop(L, 1);
    }
  }
  lua_pushglobaltable(L);
  const int globals = lua_gettop(L);
  lua_newtable(L);
  const int seen = lua_gettop(L);
  while (in.value<std::uint8_t>()) {
    const std::string name = in.text();
    lua_pushlstring(L, name.data(), name.size());
    lua_pushvalue(L, -1);
    lua_rawget(L, globals);
    reader.value(lua_gettop(L));
    lua_remove(L, -2);
    lua_pushvalue(L, -2);
    lua_insert(L, -2);
    lua_rawset(L, globals);
    lua_pushboolean(L, 1);
    lua_rawset(L, seen);
  }
  // Globals made since the checkpoint's state: gone.
  std::vector<std::string> stale;
  lua_pushnil(L);
  while (lua_next(L, globals)) {
    lua_pop(L, 1);
    if (lua_type(L, -1) != LUA_TSTRING || in_registry_set(L, &baseline_key, -1)) continue;
    lua_pushvalue(L, -1);
    if (lua_rawget(L, seen) == LUA_TNIL) stale.emplace_back(lua_tostring(L, -2));
    lua_pop(L, 1);
  }
  for (const auto& name : stale) {
    lua_pushnil(L);
    lua_setfield(L, globals, name.c_str());
  }
  lua_pop(L, 2);
  for (SceneSim& sim : context_.sims) {
    if (in.value<std::uint64_t>() != sim.callbacks.size())
      differs("simulation " + std::to_string(sim.number) + " has another number of callbacks");
    for (const Callback& callback : sim.callbacks) {
      lua_rawgeti(L, LUA_REGISTRYINDEX, callback.function_ref);
      reader.value(lua_gettop(L));
      lua_pop(L, 2);
    }
    if (in.value<std::uint64_t>() != sim.records.size())
      differs("simulation " + std::to_string(sim.number) + " has another number of records");
    for (const Record& record : sim.records)
      for (const RecordColumn& column : record.columns)
        if (column.function_ref != LUA_NOREF) {
          lua_rawgeti(L, LUA_REGISTRYINDEX, column.function_ref);
          reader.value(lua_gettop(L));
          lua_pop(L, 2);
        }
  }
  for (std::uint64_t& s : state_) in.value(s);
}

// ------------------------------------------------------------ journal

namespace {

/// The 10 numbers of sim:particle's result table at `index` (pushed by push_particle).
ParticleView particle_view(lua_State* L, int index) {
  index = lua_absindex(L, index);
  ParticleView view;
  auto vec3 = [&](const char* key, Vec3& out) {
    lua_getfield(L, index, key);
    for (int k = 0; k < 3; ++k) {
      lua_rawgeti(L, -1, k + 1);
      out[k] = lua_tonumber(L, -1);
      lua_pop(L, 1);
    }
    lua_pop(L, 1);
  };
  vec3("position", view.position);
  vec3("velocity", view.velocity);
  vec3("angular_velocity", view.angular_velocity);
  lua_getfield(L, index, "radius");
  view.radius = lua_tonumber(L, -1);
  lua_pop(L, 1);
  return view;
}

bool is_particle_call(const char* name, int results) { return results == 1 && std::string_view(name) == "sim:particle"; }

}  // namespace

int Checkpoints::binding_returned(lua_State* L, const char* name, int results) {
  if (mode_ == Mode::off || std::string_view(name) == "sim:run" || !script_outside_runs()) return results;
  const int base = lua_gettop(L) - results + 1;
  if (mode_ == Mode::record && is_particle_call(name, results)) {
    journal_.value<std::uint8_t>(particle_entry);
    journal_.value(particle_view(L, base));
    return results;
  }
  if (mode_ == Mode::record) {
    journal_.value<std::uint8_t>(call_entry);
    journal_.text(name);
    journal_.value<std::int32_t>(results);
    LuaWriter writer(L, journal_);
    for (int k = 0; k < results; ++k) writer.value(base + k);
    return results;
  }
  if (journaled_call(name, results) == particle_entry_results) {
    push_particle(L, loaded_->replay->value<ParticleView>());
    lua_replace(L, base);
    return results;
  }
  LuaReader reader(L, *loaded_->replay);
  for (int k = 0; k < results; ++k) {
    reader.value(base + k);
    lua_replace(L, base + k);
  }
  return results;
}

int Checkpoints::journaled_call(const char* name, int results) {
  StateReader& in = *loaded_->replay;
  auto other_path = [&](const std::string& then) {
    throw Error("cannot resume: here the scene calls " + std::string(name) + " where the run that wrote the " +
                "checkpoint " + then + " (was the scene or a file it reads changed?)");
  };
  if (in.at_end()) other_path("was already in the sim:run it was written in");
  const auto entry = in.value<std::uint8_t>();
  if (entry == particle_entry) {
    if (std::string_view(name) != "sim:particle") other_path("called sim:particle");
    if (results >= 0 && results != 1) other_path("got another number of results");
    return particle_entry_results;
  }
  if (entry != call_entry) other_path("called sim:run");
  const std::string then = in.text();
  if (then != name) other_path("called " + then);
  const int journaled = in.value<std::int32_t>();
  if (results >= 0 && journaled != results) other_path("got another number of results");
  return journaled;
}

int Checkpoints::replayed_query(lua_State* L, const char* name) {
  // Bindings that only read the simulation. Replayed before the checkpoint's run, the
  // simulation is not yet where it was when they were called (particles fed by callbacks
  // are missing), so they are answered from the journal without running.
  static constexpr std::string_view queries[] = {
      "sim:time",  "sim:step_count", "sim:particle_count", "sim:kinetic_energy", "sim:max_speed", "sim:particle",
      "wall:force", "tool:force",    "tool:torque",        "tool:position",      "tool:velocity", "tool:bounds",
      "sink:removed", "sim:removed", "insertion:inserted"};
  if (mode_ != Mode::replay || loaded_->replay->at_end() || !script_outside_runs()) return -1;
  if (std::find(std::begin(queries), std::end(queries), std::string_view(name)) == std::end(queries)) return -1;
  const int results = journaled_call(name, -1);
  if (results == particle_entry_results) {
    push_particle(L, loaded_->replay->value<ParticleView>());
    return 1;
  }
  LuaReader reader(L, *loaded_->replay);
  for (int k = 0; k < results; ++k) reader.value(0);  // pushed above the call's arguments
  return results;
}

bool Checkpoints::skips_finished_run() const { return mode_ == Mode::replay && !loaded_->replay->at_end(); }

bool Checkpoints::resumes_here() const { return mode_ == Mode::replay && loaded_->replay->at_end(); }

void Checkpoints::skip_finished_run(SceneSim& sim, const std::string& where) {
  StateReader& in = *loaded_->replay;
  if (in.value<std::uint8_t>() != run_end_entry)
    throw SceneError("cannot resume: the scene runs sim:run at " + where +
                     " where the run that wrote the checkpoint called a function (was the scene changed?)");
  read_lua_state(context_.L, in);
  context_.progress << "firn: resuming: sim:run at " << where << " (simulation " << sim.number
                    << ") had finished before the checkpoint" << std::endl;
}

void Checkpoints::run_finished() {
  if (mode_ != Mode::record) return;
  journal_.value<std::uint8_t>(run_end_entry);
  write_lua_state(context_.L, journal_);
}

// ------------------------------------------------------- the checkpoint file

void Checkpoints::write(SceneSim& sim, RunSpan span, const std::string& where) {
  const auto started = std::chrono::steady_clock::now();
  StateWriter out;
  out.tag("firn checkpoint");
  out.value(format_version);
  out.section("header");
  out.text(fs::absolute(context_.options.path).lexically_normal().string());
  out.value<std::uint64_t>(file_hash(context_.options.path));
  out.text(current_dir());
  out.text(context_.options.out_dir.string());
  out.value<std::uint64_t>(context_.options.sets.size());
  for (const auto& [key, value] : context_.options.sets) {
    out.text(key);
    out.text(value);
  }
  out.value<std::uint64_t>(inputs_.size());
  for (const auto& [file, hash] : inputs_) {
    out.text(file);
    out.value(hash);
  }
  out.end_section();
  out.section("journal");
  out.text(journal_.bytes());
  out.end_section();
  out.section("script");
  out.value(sim.number);
  out.value(runs_started_);
  out.text(where);
  out.value(span);
  write_lua_state(context_.L, out);
  out.value<std::uint64_t>(context_.sims.size());
  out.end_section();
  for (const SceneSim& s : context_.sims) {
    out.section("simulation " + std::to_string(s.number));
    write_scene_sim(out, s);
    s.simulation->write_state(out);
    out.end_section();
  }
  out.section("results");
  const SceneOutcome& outcome = context_.outcome;
  out.value<std::uint64_t>(outcome.results.size());
  for (const SceneResult& r : outcome.results) {
    out.text(r.name);
    out.value(r.value);
    out.text(r.unit);
    out.text(r.paper);
  }
  out.value(outcome.steps);
  out.value<std::uint64_t>(outcome.output_dirs.size());
  for (const auto& dir : outcome.output_dirs) out.text(dir.string());
  out.end_section();
  out.tag("end");
  const fs::path path = file();
  std::error_code error;
  fs::create_directories(path.parent_path(), error);
  Communicator* ranks = context_.options.communicator.get();
  if (ranks) {
    rank_slot_ = write_rank_checkpoint(*ranks, path, rank_slot_, sim.simulation->step_count(), out.bytes());
  } else {
    try {
      io::write_file_atomically(path, out.bytes());
    } catch (const std::exception& e) {
      throw Error(std::string("checkpoint not written, the run stops (the last checkpoint, if any, is kept): ") +
                  e.what());
    }
  }
  const auto now = std::chrono::steady_clock::now();
  char line[240];
  std::snprintf(line, sizeof line, "firn: checkpoint at step %lld: %s%s, %.3g MB%s (journal %.3g MB), %.2g s\n",
                static_cast<long long>(sim.simulation->step_count()), path.string().c_str(),
                ranks ? (" and the files of " + std::to_string(ranks->size()) + " ranks in " + rank_files_folder).c_str() : "",
                static_cast<double>(out.bytes().size()) / 1e6, ranks ? " on rank 0" : "",
                static_cast<double>(journal_.bytes().size()) / 1e6, std::chrono::duration<double>(now - started).count());
  context_.progress << line << std::flush;
  last_written_ = now;
  wrote_ = true;
}

namespace {

/// The header section (Checkpoints::write), read to its end.
CheckpointHeader read_header(StateReader& in) {
  CheckpointHeader h;
  in.section("header");
  h.scene = in.text();
  h.scene_hash = in.value<std::uint64_t>();
  h.dir = in.text();
  h.out_dir = in.text();
  for (auto n = in.value<std::uint64_t>(); n > 0; --n) {
    std::string key = in.text();
    h.sets[key] = in.text();
  }
  h.inputs.resize(in.value<std::uint64_t>());
  for (auto& [file, hash] : h.inputs) {
    file = in.text();
    in.value(hash);
  }
  in.end_section();
  return h;
}

}  // namespace

std::optional<CheckpointHeader> checkpoint_header(const fs::path& file) {
  try {
    const std::string bytes = read_checkpoint_file(file);
    StateReader in(bytes, file.string());
    in.tag("firn checkpoint");
    if (in.value<std::uint32_t>() != format_version) return std::nullopt;
    return read_header(in);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void Checkpoints::start_resume(const fs::path& given) {
  fs::path path = given;
  std::error_code error;
  if (fs::is_directory(path, error)) path /= file_name;
  auto loaded = std::make_unique<Loaded>();
  loaded->file = path;
  loaded->bytes = read_checkpoint_file(path);
  Communicator* ranks = context_.options.communicator.get();
  if (is_manifest(loaded->bytes)) {  // over MPI ranks: this rank's file
    RankCheckpoint mine = read_rank_checkpoint(ranks, path, loaded->bytes);
    loaded->bytes = std::move(mine.bytes);
    loaded->file = mine.file;
    rank_slot_ = mine.slot;
  } else if (ranks) {
    throw SceneError("cannot resume: " + path.string() + " is the checkpoint of a run as one process (without "
                     "mpirun): resume it without mpirun");
  }
  loaded->rest = std::make_unique<StateReader>(loaded->bytes, loaded->file.string());
  StateReader& in = *loaded->rest;
  in.tag("firn checkpoint");
  if (const auto version = in.value<std::uint32_t>(); version != format_version)
    throw SceneError(path.string() + ": a checkpoint of another Firn version (format " + std::to_string(version) +
                     ", this Firn reads " + std::to_string(format_version) + "), or a damaged one: cannot resume it");
  // Every section's checksum first, so a damaged file is refused before the scene's set-up.
  StateReader(in).check_sections("end");
  CheckpointHeader header = read_header(in);
  const fs::path here = fs::absolute(context_.options.path).lexically_normal();
  if (header.scene != here.string())
    throw SceneError(path.string() + " is a checkpoint of " + header.scene + ", not of " + here.string());
  if (header.scene_hash != file_hash(context_.options.path))
    throw SceneError("cannot resume: " + here.string() + " has changed since " + path.string() + " was written");
  if (header.dir != current_dir())
    throw SceneError("cannot resume: run it from the folder the run started in (" + header.dir +
                     "): the scene's relative paths are relative to it");
  const std::string& out_dir = header.out_dir;
  if (out_dir != context_.options.out_dir.string())
    throw SceneError("cannot resume: the run wrote to --out " + (out_dir.empty() ? "(none)" : out_dir) +
                     "; give the same --out");
  if (header.sets != context_.options.sets) {
    std::string list;
    for (const auto& [key, value] : header.sets) list += " --set " + key + "=" + value;
    throw SceneError("cannot resume: give the same --set values as the run that wrote the checkpoint:" +
                     (list.empty() ? std::string(" none") : list));
  }
  // The files the scene read (meshes, packings, Lua modules): the same content, or the
  // replay would build another set-up than the one the checkpoint continues.
  std::vector<std::pair<std::string, std::uint64_t>> inputs = std::move(header.inputs);
  for (auto& [file, hash] : inputs) {
    std::error_code missing;
    if (!fs::is_regular_file(file, missing))
      throw SceneError("cannot resume: " + file + ", which the scene read, is gone since " + path.string() +
                       " was written");
    if (file_hash(file) != hash)
      throw SceneError("cannot resume: " + file + ", which the scene read, has changed since " + path.string() +
                       " was written");
  }
  in.section("journal");
  loaded->journal = in.text();
  in.end_section();
  loaded->replay = std::make_unique<StateReader>(loaded->journal, path.string());
  loaded_ = std::move(loaded);
  inputs_ = std::move(inputs);
  resumed_from_ = path;
  mode_ = Mode::replay;
}

RunSpan Checkpoints::resume_run(SceneSim& sim, const std::string& where) {
  StateReader& in = *loaded_->rest;
  in.section("script");
  const int number = in.value<int>();
  const auto runs = in.value<std::int64_t>();
  const std::string then = in.text();
  if (number != sim.number || runs != runs_started_ || then != where)
    throw SceneError("cannot resume: the checkpoint was written in sim:run at " + then + " (simulation " +
                     std::to_string(number) + "), but the scene arrived at " + where + " (simulation " +
                     std::to_string(sim.number) + ")");
  const RunSpan span = in.value<RunSpan>();
  read_lua_state(context_.L, in);
  if (in.value<std::uint64_t>() != context_.sims.size())
    throw SceneError("cannot resume: the scene has another number of simulations");
  in.end_section();
  for (SceneSim& s : context_.sims) {
    in.section("simulation " + std::to_string(s.number));
    read_scene_sim(in, s);
    s.simulation->read_state(in);
    in.end_section();
  }
  in.section("results");
  SceneOutcome& outcome = context_.outcome;
  std::vector<SceneResult> results(in.value<std::uint64_t>());
  for (SceneResult& r : results) {
    r.name = in.text();
    in.value(r.value);
    r.unit = in.text();
    r.paper = in.text();
  }
  outcome.results = std::move(results);
  in.value(outcome.steps);
  outcome.output_dirs.resize(in.value<std::uint64_t>());
  for (auto& dir : outcome.output_dirs) dir = in.text();
  in.end_section();
  in.tag("end");
  journal_.bytes() = std::move(loaded_->journal);
  const fs::path from = loaded_->file;
  loaded_.reset();
  mode_ = Mode::record;
  last_written_ = std::chrono::steady_clock::now();
  const Simulation& s = *sim.simulation;
  char time[32];
  std::snprintf(time, sizeof time, "%.6g", s.time());
  context_.progress << "firn: resumed from " << from.string() << ": step " << s.step_count() << ", t = " << time
                    << " s, in sim:run at " << where << std::endl;
  return span;
}

void Checkpoints::between_chunks(SceneSim& sim, RunSpan span, const std::string& where) {
  if (mode_ != Mode::record) return;
  bool interrupted = context_.options.interrupt && context_.options.interrupt->load();
  const double minutes = context_.options.checkpoint_minutes;
  const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_written_).count();
  bool due = minutes > 0 && since >= 60.0 * minutes;
  if (Communicator* ranks = context_.options.communicator.get()) {
    // Every rank writes and stops at the same step: on an interrupt that any rank got (its
    // signal for the exit status), and at the interval by rank 0's clock.
    std::atomic<int>* signal = context_.options.interrupt_signal;
    double agreed[3] = {interrupted ? 1.0 : 0.0, ranks->rank() == 0 && due ? 1.0 : 0.0,
                        signal ? static_cast<double>(signal->load()) : 0.0};
    ranks->max(agreed, 3);
    interrupted = agreed[0] > 0.0;
    due = agreed[1] > 0.0;
    if (interrupted && signal && signal->load() == 0) signal->store(static_cast<int>(agreed[2]));
  }
  if (interrupted || due) write(sim, span, where);
  if (!interrupted) return;
  std::string command = "firn run " + context_.options.path.string();
  for (const auto& [key, value] : context_.options.sets) command += " --set " + key + "=" + value;
  if (!context_.options.out_dir.empty()) command += " --out " + context_.options.out_dir.string();
  command += " --resume " + file().parent_path().string();
  interrupted_ = "interrupted at step " + std::to_string(sim.simulation->step_count()) + ": checkpoint written to " +
                 file().string() + "; continue with\n  " + command;
  stop_lua_now(context_.L);  // so that a pcall in the scene cannot go on after it
  throw Interrupted(interrupted_);
}

void Checkpoints::note_input(const fs::path& path) {
  if (mode_ == Mode::off) return;
  std::error_code error;
  const std::string file = fs::absolute(path, error).lexically_normal().string();
  for (const auto& [known, hash] : inputs_)
    if (known == file) return;
  if (fs::is_regular_file(file, error)) inputs_.emplace_back(file, file_hash(file));
}

namespace {

/// dofile and loadfile as Lua's (their upvalue), noting the file they read first.
int noting_file_loader(lua_State* L) {
  if (lua_type(L, 1) == LUA_TSTRING) {
    try {
      SceneContext::of(L).checkpoints->note_input(lua_tostring(L, 1));
    } catch (const std::exception&) {
      // Not noted (out of memory): the resume then does not check that file.
    }
  }
  const int given = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, given, LUA_MULTRET);  // errors travel on: no C++ object lives in this frame
  return lua_gettop(L);
}

/// require's searcher of Lua files, as Lua's (its upvalue), noting the file it found.
int noting_searcher(lua_State* L) {
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, LUA_MULTRET);
  if (lua_gettop(L) >= 2 && lua_type(L, 1) == LUA_TFUNCTION && lua_type(L, 2) == LUA_TSTRING) {
    try {
      SceneContext::of(L).checkpoints->note_input(lua_tostring(L, 2));
    } catch (const std::exception&) {
    }
  }
  return lua_gettop(L);
}

}  // namespace

void Checkpoints::track_inputs(lua_State* L) {
  for (const char* name : {"dofile", "loadfile"}) {
    lua_getglobal(L, name);
    lua_pushcclosure(L, noting_file_loader, 1);
    lua_setglobal(L, name);
  }
  lua_getglobal(L, "package");
  if (lua_getfield(L, -1, "searchers") == LUA_TTABLE) {
    lua_rawgeti(L, -1, 2);  // the searcher of Lua files (package.path)
    lua_pushcclosure(L, noting_searcher, 1);
    lua_rawseti(L, -2, 2);
  }
  lua_pop(L, 2);
}

void Checkpoints::scene_finished() {
  if (mode_ == Mode::off) return;
  std::error_code error;
  const bool resumed_this = !resumed_from_.empty() && fs::equivalent(resumed_from_, file(), error);
  if (!wrote_ && !resumed_this) return;
  if (Communicator* ranks = context_.options.communicator.get()) remove_rank_checkpoint(*ranks, file());
  else fs::remove(file(), error);
}

}  // namespace firn::scene
