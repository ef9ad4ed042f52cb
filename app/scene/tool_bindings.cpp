// sim:tool and the tool object: a mesh file placed in the scene, its motion
// (constant, functions of time, stages, servo) and what it reads back.
#include "scene/binding_util.hpp"

#include <firn/tool.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace firn::scene {

namespace {

struct ToolHandle {
  SceneSim* sim;
  Index tool;
};

ToolHandle& self_tool(lua_State* L) {
  auto* tool = static_cast<ToolHandle*>(luaL_testudata(L, 1, tool_metatable));
  if (!tool) throw ArgError("call it on a tool with a colon, tool:method(); got " + describe_value(L, 1));
  return *tool;
}

Tool& tool_of(const ToolHandle& handle) { return handle.sim->simulation->tools().at(static_cast<std::size_t>(handle.tool)); }

/// A relative mesh path: the working directory first, then the scene file's folder.
std::filesystem::path find_mesh(const SceneContext& context, const std::string& file) {
  namespace fs = std::filesystem;
  const fs::path given(file);
  std::error_code error;
  if (given.is_absolute() || fs::exists(given, error)) return given;
  const fs::path beside = context.options.path.parent_path() / given;
  if (fs::exists(beside, error)) return beside;
  throw ArgError("key 'mesh': no file '" + file + "' in the working directory (" + fs::current_path(error).string() +
                 ") or next to the scene (" + (beside.parent_path().empty() ? fs::path(".") : beside.parent_path()).string() +
                 ")");
}

std::string format_length(double metres) {
  char text[32];
  if (metres >= 1.0) std::snprintf(text, sizeof text, "%.4g m", metres);
  else if (metres >= 1e-3) std::snprintf(text, sizeof text, "%.4g mm", metres * 1e3);
  else std::snprintf(text, sizeof text, "%.4g um", metres * 1e6);
  return text;
}

/// A velocity key: a constant {x, y, z} or a Lua function of time returning one.
void read_velocity(lua_State* L, const Args& args, const char* key, Vec3& constant,
                   std::function<Vec3(double)>& of_time) {
  if (!args.has(key)) return;
  args.push(key);
  if (lua_type(L, -1) == LUA_TFUNCTION) {
    lua_Debug where;  // the function's file and line, for its errors during the run
    lua_pushvalue(L, -1);
    lua_getinfo(L, ">S", &where);
    const int ref = luaL_ref(L, LUA_REGISTRYINDEX);  // kept for the scene's lifetime
    const std::string what = std::string("the function of key '") + key + "' (" + where.short_src + ":" +
                             std::to_string(where.linedefined) + ")";
    of_time = [L, ref, what](double t) {
      lua_rawgeti(L, LUA_REGISTRYINDEX, ref);
      lua_pushnumber(L, t);
      try {
        protected_call(L, 1, 1);
      } catch (const LuaError& e) {  // the solver calls it mid-run: say which function, and when
        throw LuaError(std::string(e.what()) + " (in " + what + ", at t = " + format_number(t) + " s)");
      }
      const Vec3 v = read_vec3(L, -1, what + " (at t = " + format_number(t) + " s)");
      lua_pop(L, 1);
      return v;
    };
    return;
  }
  constant = read_vec3(L, -1, std::string("key '") + key + "'");
  lua_pop(L, 1);
}

ToolMotion read_servo(lua_State* L, int index, const Tool& tool) {
  Args args(L, index, schema_of("tool servo"));
  ToolMotion m;
  m.kind = ToolMotion::Kind::servo;
  m.axis = args.vec3("axis");
  if (!(m.axis.norm() > 0)) throw ArgError("key 'axis' must not be the zero vector");
  m.axis.normalize();
  if (args.has("force") == args.has("stress")) throw ArgError("give the target as force or as stress, one of them");
  if (args.has("area") && !args.has("stress")) throw ArgError("key 'area' goes with stress");
  if (args.has("force")) {
    m.target_force = args.number("force");
  } else {
    const double area =
        args.has("area") ? args.number("area") : tool.mesh.projected_area(tool.orientation.conjugate() * m.axis);
    if (!(area > 0)) throw ArgError("the tool shows no area along the servo axis; give key 'area'");
    m.target_force = args.number("stress") * area;
  }
  if (m.target_force == 0.0) throw ArgError("the servo's target must not be zero");
  m.max_speed = args.number("max_speed");
  if (args.has("gain")) m.gain = args.number("gain");
  return m;
}

/// One motion from velocity / angular_velocity / servo keys of `args`.
ToolMotion read_single_motion(lua_State* L, const Args& args, const Tool& tool) {
  if (args.has("servo")) {
    args.push("servo");
    const int index = lua_gettop(L);
    ToolMotion m;
    try {
      m = read_servo(L, index, tool);
    } catch (const ArgError& e) {
      throw ArgError(std::string("key 'servo': ") + e.what());
    }
    lua_pop(L, 1);
    read_velocity(L, args, "velocity", m.velocity, m.velocity_of_time);  // its part across the axis rides along
    read_velocity(L, args, "angular_velocity", m.angular_velocity, m.angular_velocity_of_time);  // a rolling wheel
    return m;
  }
  ToolMotion m;
  read_velocity(L, args, "velocity", m.velocity, m.velocity_of_time);
  read_velocity(L, args, "angular_velocity", m.angular_velocity, m.angular_velocity_of_time);
  return m;
}

/// The motion keys of sim:tool or tool:move: stages, or one motion.
std::vector<ToolMotion> read_motion(lua_State* L, const Args& args, const Tool& tool) {
  if (!args.has("stages")) return {read_single_motion(L, args, tool)};
  if (args.has("velocity") || args.has("angular_velocity") || args.has("servo"))
    throw ArgError("give stages, or velocity/angular_velocity/servo, not both");
  std::vector<ToolMotion> stages;
  args.push("stages");
  const int list = lua_gettop(L);
  const auto n = static_cast<int>(lua_rawlen(L, list));
  if (n == 0) throw ArgError("key 'stages' must list at least one stage");
  for (int k = 1; k <= n; ++k) {
    lua_rawgeti(L, list, k);
    try {
      Args stage(L, lua_gettop(L), schema_of("tool stage"));
      ToolMotion m = read_single_motion(L, stage, tool);
      m.name = stage.has("name") ? stage.string("name") : "stage " + std::to_string(k);
      if (stage.has("duration")) m.duration = stage.number("duration");
      else if (k < n) throw ArgError("only the last stage may leave out its duration");
      stages.push_back(std::move(m));
    } catch (const ArgError& e) {
      throw ArgError("key 'stages' entry " + std::to_string(k) + ": " + e.what());
    }
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  return stages;
}

Eigen::Matrix3d rotation_xyz(const Vec3& angles) {
  return (Eigen::AngleAxisd(angles.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(angles.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(angles.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

}  // namespace

/// Warns once per tool when its mesh is far larger or smaller than the particles:
/// most likely a unit mistake (a CAD file in millimetres read as metres).
void check_tool_size(SceneSim& sim, std::size_t index) {
  if (sim.tool_marks.size() <= index) sim.tool_marks.resize(index + 1);
  auto& mark = sim.tool_marks[index];
  const ParticleStore& p = sim.simulation->particles();
  if (mark.size_checked || p.size() == 0) return;
  mark.size_checked = true;
  std::vector<double> radii(p.radius.begin(), p.radius.end());
  std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
  const double diameter = 2.0 * radii[radii.size() / 2];
  const Tool& tool = sim.simulation->tools()[index];
  const double size = (tool.mesh.upper() - tool.mesh.lower()).norm();
  const double ratio = size / diameter;
  char factor[32];
  std::snprintf(factor, sizeof factor, "%.3g", ratio);
  if (ratio > 1e4)
    sim.context.warnings << "firn: warning: tool '" << tool.name << "' is " << factor << " particle diameters across ("
                         << format_length(size) << " against " << format_length(diameter)
                         << " particles): is the mesh in millimetres? Then give scale = 0.001\n";
  else if (ratio < 0.5)
    sim.context.warnings << "firn: warning: tool '" << tool.name << "' is only " << factor
                         << " particle diameters across (" << format_length(size) << " against "
                         << format_length(diameter) << " particles): check the mesh's units and scale\n";
}

int firn_mesh_region(lua_State* L) {
  SceneContext& context = SceneContext::of(L);
  Args args(L, 1, schema_of("firn.mesh_region"));
  const std::filesystem::path path = find_mesh(context, args.string("mesh"));
  context.checkpoints->note_input(path);
  TriangleMesh mesh;
  try {
    mesh = TriangleMesh::load(path.string(), args.number("scale"));
  } catch (const Error& e) {
    throw ArgError(std::string("key 'mesh': ") + e.what());
  }
  mesh.transform(rotation_xyz(args.vec3("rotate")), args.vec3("at"));
  try {
    new_userdata(L, region_metatable, PackingRegion::closed_mesh(std::move(mesh), path.string()));
  } catch (const Error& e) {
    throw ArgError(std::string("key 'mesh': ") + e.what());
  }
  return 1;
}

int sim_tool(lua_State* L) {
  SceneSim& sim = self_sim(L);
  Args args(L, 2, schema_of("sim:tool"));
  const std::filesystem::path path = find_mesh(sim.context, args.string("mesh"));
  sim.context.checkpoints->note_input(path);
  Tool tool;
  MeshReport report;
  try {
    tool.mesh = TriangleMesh::load(path.string(), args.number("scale"), &report);
  } catch (const Error& e) {
    throw ArgError(std::string("key 'mesh': ") + e.what());
  }
  auto& tools = sim.simulation->tools();
  tool.name = args.has("name") ? args.string("name") : "tool " + std::to_string(tools.size() + 1);
  for (const Tool& other : tools)
    if (other.name == tool.name) throw ArgError("a tool named '" + tool.name + "' exists already");
  const Eigen::Matrix3d rotation = rotation_xyz(args.vec3("rotate"));
  tool.position = args.vec3("at");
  tool.orientation = Eigen::Quaterniond(rotation);
  tool.material = sim.material_id(args.material("material"));
  const Vec3 pivot = args.has("pivot") ? args.vec3("pivot") : tool.position;
  tool.pivot_body = rotation.transpose() * (pivot - tool.position);
  tool.set_motion(read_motion(L, args, tool), sim.simulation->time());
  const Vec3 extent = tool.mesh.upper() - tool.mesh.lower();
  std::ostream& out = sim.context.info;
  out << "tool '" << tool.name << "': " << path.string() << ", " << tool.mesh.triangle_count() << " triangles, "
      << tool.mesh.vertices().size() << " vertices, size " << format_length(extent.x()) << " x "
      << format_length(extent.y()) << " x " << format_length(extent.z()) << "\n"
      << std::flush;
  if (report.degenerate_dropped > 0)
    sim.context.warnings << "firn: warning: tool '" << tool.name << "' (" << path.string() << "): dropped "
                         << report.degenerate_dropped << " zero-area triangle(s) of " << report.triangles_read << "\n";
  const Index index = sim.simulation->add_tool(std::move(tool));
  check_tool_size(sim, static_cast<std::size_t>(index));
  new_userdata(L, tool_metatable, ToolHandle{&sim, index});
  return 1;
}

namespace {

int tool_move(lua_State* L) {
  const ToolHandle& handle = self_tool(L);
  Args args(L, 2, schema_of("tool:move"));
  Tool& tool = tool_of(handle);
  tool.set_motion(read_motion(L, args, tool), handle.sim->simulation->time());
  return 0;
}

int tool_force(lua_State* L) {
  push_vec3(L, tool_of(self_tool(L)).force);
  return 1;
}

int tool_torque(lua_State* L) {
  push_vec3(L, tool_of(self_tool(L)).torque);
  return 1;
}

ForceMark& mean_force_mark(const ToolHandle& handle) {
  auto& marks = handle.sim->tool_marks;
  const auto k = static_cast<std::size_t>(handle.tool);
  if (marks.size() <= k) marks.resize(k + 1);
  return marks[k].mean_force;
}

int tool_mean_torque(lua_State* L) {
  const ToolHandle& handle = self_tool(L);
  ForceMark since = mean_force_mark(handle);  // a copy: only tool:mean_force moves the mark
  push_vec3(L, tool_of(handle).means_since(since).torque);
  return 1;
}

int tool_mean_force(lua_State* L) {
  const ToolHandle& handle = self_tool(L);
  const ForceMeans means = tool_of(handle).means_since(mean_force_mark(handle));
  push_vec3(L, means.force);
  push_vec3(L, means.torque);
  lua_pushinteger(L, static_cast<lua_Integer>(means.steps));
  return 3;
}

int tool_bounds(lua_State* L) {
  const Tool& tool = tool_of(self_tool(L));
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& v : tool.mesh.vertices()) {
    const Vec3 x = tool.to_world(v);
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  lua_createtable(L, 0, 2);
  set_field(L, "min", lo);
  set_field(L, "max", hi);
  return 1;
}

int tool_position(lua_State* L) {
  push_vec3(L, tool_of(self_tool(L)).pivot());
  return 1;
}

int tool_velocity(lua_State* L) {
  push_vec3(L, tool_of(self_tool(L)).velocity());
  return 1;
}

int tool_stage(lua_State* L) {
  const Tool& tool = tool_of(self_tool(L));
  const std::string name = tool.stage() < tool.stages().size() ? tool.stages()[tool.stage()].name : "done";
  lua_pushstring(L, name.c_str());
  return 1;
}

int tool_name(lua_State* L) {
  lua_pushstring(L, tool_of(self_tool(L)).name.c_str());
  return 1;
}

int tool_tostring(lua_State* L) {
  const Tool& tool = tool_of(self_tool(L));
  const std::string text = "firn tool '" + tool.name + "' (" + std::to_string(tool.mesh.triangle_count()) + " triangles)";
  lua_pushstring(L, text.c_str());
  return 1;
}

}  // namespace

void install_tool_class(lua_State* L) {
  new_class(L, tool_metatable,
            {{"tool:move", "move", tool_move},
             {"tool:force", "force", tool_force},
             {"tool:torque", "torque", tool_torque},
             {"tool:mean_force", "mean_force", tool_mean_force},
             {"tool:mean_torque", "mean_torque", tool_mean_torque},
             {"tool:position", "position", tool_position},
             {"tool:bounds", "bounds", tool_bounds},
             {"tool:velocity", "velocity", tool_velocity},
             {"tool:stage", "stage", tool_stage},
             {"tool:name", "name", tool_name}},
            {"tostring", "__tostring", tool_tostring});
}

}  // namespace firn::scene
