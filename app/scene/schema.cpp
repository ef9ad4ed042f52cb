#include "scene/schema.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <stdexcept>

namespace firn::scene {

std::string_view type_name(ValueType type) {
  switch (type) {
    case ValueType::number: return "number";
    case ValueType::integer: return "integer";
    case ValueType::string: return "string";
    case ValueType::boolean: return "boolean";
    case ValueType::vec3: return "vec3";
    case ValueType::function: return "function";
    case ValueType::table: return "table";
    case ValueType::material: return "material";
    case ValueType::region: return "region";
    case ValueType::list: return "list";
    case ValueType::any: return "value";
  }
  return "value";
}

bool Range::contains(double x) const {
  if (lower && !(lower->inclusive ? x >= lower->value : x > lower->value)) return false;
  if (upper && !(upper->inclusive ? x <= upper->value : x < upper->value)) return false;
  return x == x;  // NaN is in no range
}

std::string Range::text() const {
  if (lower && upper)
    return "in " + std::string(lower->inclusive ? "[" : "(") + format_number(lower->value) + ", " +
           format_number(upper->value) + (upper->inclusive ? "]" : ")");
  if (lower) return (lower->inclusive ? ">= " : "> ") + format_number(lower->value);
  if (upper) return (upper->inclusive ? "<= " : "< ") + format_number(upper->value);
  return "";
}

const KeySpec* FunctionSchema::find(std::string_view key) const {
  for (const auto& k : keys)
    if (k.name == key) return &k;
  return nullptr;
}

namespace {

Range above(double x) { return {Bound{x, false}, std::nullopt}; }
Range at_least(double x) { return {Bound{x, true}, std::nullopt}; }
Range between(double lo, bool lo_inclusive, double hi, bool hi_inclusive) {
  return {Bound{lo, lo_inclusive}, Bound{hi, hi_inclusive}};
}

constexpr auto number = ValueType::number;
constexpr auto integer = ValueType::integer;
constexpr auto string = ValueType::string;
constexpr auto boolean = ValueType::boolean;
constexpr auto vec3 = ValueType::vec3;
constexpr auto function = ValueType::function;
constexpr auto table = ValueType::table;
constexpr auto material = ValueType::material;
constexpr auto region = ValueType::region;
constexpr auto list = ValueType::list;

const std::string required;  // an empty default marks a required key

KeySpec key(std::string name, ValueType type, std::string unit, std::string fallback, Range range,
            std::string meaning) {
  return KeySpec{std::move(name), type, std::move(unit), std::move(fallback), range, std::move(meaning),
                 ValueType::any, {}, true, {}};
}
/// A key whose value must be in `range` and is refused beyond `physical` unless forced.
KeySpec physical_key(std::string name, ValueType type, std::string unit, std::string fallback, Range range,
                     Range physical, std::string meaning) {
  KeySpec k = key(std::move(name), type, std::move(unit), std::move(fallback), range, std::move(meaning));
  k.physical = physical;
  return k;
}
KeySpec any_number_key(std::string name, std::string meaning) {
  KeySpec k = key(std::move(name), ValueType::number, "", required, {}, std::move(meaning));
  k.finite = false;
  return k;
}
KeySpec list_key(std::string name, ValueType element, std::string unit, std::string fallback, std::string meaning,
                 std::vector<std::string> choices = {}) {
  return KeySpec{std::move(name), list, std::move(unit), std::move(fallback), {}, std::move(meaning), element,
                 std::move(choices), true, {}};
}

// Shared by every function that places particles.
KeySpec velocity_key() {
  return key("velocity", vec3, "m/s", "{0, 0, 0}", {}, "initial velocity of every particle");
}
KeySpec angular_velocity_key() {
  return key("angular_velocity", vec3, "rad/s", "{0, 0, 0}", {}, "initial angular velocity of every particle");
}
KeySpec particle_material_key() {
  return key("material", material, "", required, {}, "a firn.material handle");
}
// The sphere sizes sim:pack and sim:insert take (one of the three).
KeySpec diameter_key() {
  return physical_key("diameter", number, "m", "(give diameter, sizes or lognormal)", above(0),
                      between(0, false, 20, true), "one sphere diameter");
}
KeySpec sizes_key() {
  return key("sizes", list, "", "(give diameter, sizes or lognormal)", {},
             "sizes by mass: {{diameter (m), mass fraction}, ...}, the fractions adding up to 1");
}
KeySpec lognormal_key() {
  return key("lognormal", table, "", "(give diameter, sizes or lognormal)", {},
             "sizes by number: {median = D50 (m), sigma = spread of ln D, min = m, max = m}, drawn "
             "again outside [min, max]");
}
KeySpec radius_key() {
  return physical_key("radius", number, "m", required, above(0), between(0, false, 10, true),
             "sphere radius (at most 10 m: a larger one is a unit mistake)");
}

std::vector<FunctionSchema> build_schema() {
  std::vector<FunctionSchema> s;

  s.push_back({"firn.params",
               "Declares the scene's parameters with their defaults; `firn run --set key=value` overrides one. "
               "A --set key that no firn.params call declares is bad usage (exit status 2), found at the "
               "scene's first other call, before its set-up: make every firn.params call before the others. "
               "The run's run.json lists every parameter, its value and whether --set gave it.",
               {},
               "a table of the values: each default, or its --set override converted to the default's type "
               "(number, string or boolean)",
               false, true});

  s.push_back({"firn.material",
               "A material for particles and walls (SI units).",
               {key("name", string, "", "(material N)", {}, "name in messages and the check report"),
                physical_key("density", number, "kg/m^3", required, above(0), between(0, false, 1e5, true),
                    "density of the solid (at most 1e5 kg/m^3: osmium has 2.26e4)"),
                physical_key("young", number, "Pa", required, above(0), between(1, true, 1e13, true),
                    "Young's modulus (1 Pa to 1e13 Pa: diamond has 1.2e12)"),
                key("poisson", number, "-", required, between(-1, false, 0.5, false), "Poisson's ratio"),
                key("friction", number, "-", required, at_least(0), "Coulomb friction coefficient"),
                key("restitution", number, "-", required, between(0, false, 1, true),
                    "normal coefficient of restitution"),
                key("rolling_friction", number, "-", "0", at_least(0), "rolling friction coefficient")},
               "a material handle; its fields read back (ice.density)"});

  s.push_back({"firn.box",
               "A region for sim:pack: the axis-aligned box [min, max].",
               {key("min", vec3, "m", required, {}, "lower corner"),
                key("max", vec3, "m", required, {}, "upper corner, above min in every coordinate")},
               "a region handle; its fields read back (kind = \"box\", volume, min, max)"});

  s.push_back({"firn.cylinder",
               "A region for sim:pack: an upright cylinder, its axis along z.",
               {key("base", vec3, "m", "{0, 0, 0}", {}, "centre of the bottom face"),
                key("radius", number, "m", required, above(0), "cylinder radius"),
                key("height", number, "m", required, above(0), "height along z, up from base")},
               "a region handle; its fields read back (kind = \"cylinder\", volume, base, radius, height)"});

  s.push_back({"firn.mesh_region",
               "A region for sim:pack: the inside of a closed (watertight) triangle mesh from a file, e.g. a snow "
               "block or structure from CAD. Packed as its bounding box, then cut to the spheres wholly inside.",
               {key("mesh", string, "", required, {},
                    "mesh file (STL, OBJ, PLY, ... as for sim:tool): relative to the working directory, else to the scene's folder"),
                key("scale", number, "-", "1", above(0), "factor on the file's coordinates (0.001 for a mesh in mm)"),
                key("rotate", vec3, "rad", "{0, 0, 0}", {}, "rotation about x, then y, then z, about the file's origin"),
                key("at", vec3, "m", "{0, 0, 0}", {}, "where the file's origin goes")},
               "a region handle; its fields read back (kind = \"mesh\", volume, min, max, triangles)"});

  {
    const auto face_key = [](const char* axis) {
      KeySpec k = key(axis, string, "", "\"open\"", {},
                      std::string("what the two faces across ") + axis +
                          " do: \"open\" (particles may leave), \"remove\" (a particle whose centre leaves is "
                          "deleted), \"periodic\" (what leaves comes back on the other side), or the lower and the "
                          "upper face apart, \"remove/open\" or \"open/remove\"");
      k.choices = {"open", "remove", "periodic", "remove/open", "open/remove"};
      return k;
    };
    s.push_back({"simulation domain",
                 "The `domain` table of firn.simulation: the box the particles live in, and what each face does "
                 "(docs/model.md, \"Domain, sinks and periodic boundaries\"). Removal and wrapping happen at list "
                 "builds, within half the skin of a face. A periodic axis needs 3 x (largest diameter + skin) or "
                 "more, has no wall across it, and a wall or tool along it spans the whole period.",
                 {key("min", vec3, "m", required, {}, "lower corner"), key("max", vec3, "m", required, {}, "upper corner"),
                  face_key("x"), face_key("y"), face_key("z")},
                 ""});
  }

  s.push_back({"firn.simulation",
               "Creates a simulation with one contact law (loaded from its plugin).",
               {key("timestep", number, "s", "(timestep_fraction x critical)", above(0),
                    "integration time step; give it or timestep_fraction"),
                key("timestep_fraction", number, "-", "0", at_least(0),
                    "> 0: the step as this fraction of the critical step (Rayleigh, contact and bonds), fixed by the "
                    "first call that needs the step (sim:output, sim:record, sim:every, sim:run, sim:time_step) from "
                    "the particles and bonds made before it"),
                key("gravity", vec3, "m/s^2", "{0, 0, 0}", {}, "gravitational acceleration"),
                key("contact", string, "", required, {}, "contact law plugin, e.g. \"hertz_mindlin\" (firn info lists them)"),
                key("contact_options", table, "", "{}", {}, "options of the contact law, e.g. { rolling = \"epsd2\" }"),
                key("skin", number, "m", "0", at_least(0), "Verlet list skin; 0: the solver chooses it as the run goes, 0.02-0.3 x the largest radius (docs/model.md)"),
                key("expected_speed", number, "m/s", "0", at_least(0),
                    "highest impact speed the time step must resolve; 0 derives it"),
                key("unsafe_timestep", boolean, "", "false", {}, "allow a time step above the critical one"),
                key("start_overlap", number, "-", "0.01", at_least(0),
                    "the most that particles added (at the start or between runs) may overlap another particle, "
                    "a wall or a tool, as a fraction of the smaller radius; more, or a particle behind an infinite plane "
                    "wall, is refused naming them (a large number allows it)"),
                key("sort_every", integer, "-", "20", at_least(0),
                    "re-sort particles for memory locality (recursive bisection) every N neighbour-list builds (0: never)"),
                key("domain", table, "", "(unbounded)", {},
                    "a `simulation domain` table: the box and what its faces do (open, remove, periodic)")},
               "a simulation object (sim) with the methods below"});

  s.push_back({"firn.result",
               "Reports a result: prints `result NAME = VALUE UNIT   (paper: TEXT)` and records it.",
               {key("name", string, "", required, {}, "result name"),
                any_number_key("value", "its value (inf and nan are printed as such)"),
                key("unit", string, "", required, {}, "its unit (\"-\" when dimensionless)"),
                key("paper", string, "", "\"\"", {}, "the paper's value or statement, for comparison"),
                key("nan_expected", boolean, "-", "false", {},
                    "true: a value that is not a number is what this result should give; otherwise a NaN "
                    "result ends the run with exit status 1")},
               "", true});

  s.push_back({"firn.rank",
               "This process's rank in a run over MPI ranks (0 without mpirun). The script runs on every rank; "
               "a scene that writes a file of its own writes it where firn.rank() == 0 (docs/cluster.md).",
               {}, "integer", true});
  s.push_back({"firn.ranks", "The number of MPI ranks the run is split over (1 without mpirun).", {}, "integer", true});

  s.push_back({"sim:particles",
               "Adds particles at explicit positions.",
               {list_key("positions", vec3, "m", required, "sphere centres {{x, y, z}, ...}"), radius_key(),
                particle_material_key(), velocity_key(), angular_velocity_key()},
               "a group {first, count}: particle numbers first .. first + count - 1"});

  s.push_back({"sim:lattice",
               "Adds particles on a simple cubic lattice whose centres fill the box [min, max].",
               {key("min", vec3, "m", required, {}, "lower corner of the box of centres"),
                key("max", vec3, "m", required, {}, "upper corner of the box of centres"),
                key("spacing", number, "m", required, above(0), "distance between neighbouring centres"),
                radius_key(), particle_material_key(), velocity_key(), angular_velocity_key(),
                key("jitter", number, "-", "0", between(0, true, 0.5, false),
                    "random offset of each coordinate, as a fraction of spacing"),
                key("seed", integer, "-", "1", at_least(0), "random seed of the jitter")},
               "a group {first, count}"});

  s.push_back({"sim:pack",
               "Packs spheres into a region as snow: ballistic deposition (drop and roll; or, with "
               "method = \"settling\", a gas settled under its weight: denser), then random "
               "removal that keeps the packing connected, until the density is within 1% of the target. "
               "Spheres of several sizes (`sizes` or `lognormal`) are packed by settling: their diameters are "
               "drawn for the settled gas and removed at random, so the packing keeps the distribution (docs/model.md). "
               "Prints `pack: N particles, density X kg/m3 (target Y), solid fraction F, coordination C`.",
               {key("region", region, "", required, {},
                    "a firn.box, firn.cylinder or firn.mesh_region; every sphere lies inside it. In a periodic "
                    "domain, a box spanning a periodic axis (x or y) from face to face is packed periodic across it: "
                    "no walls there, every centre inside the period (method = \"settling\" only)"),
                diameter_key(), sizes_key(), lognormal_key(),
                key("density", number, "kg/m^3", required, above(0),
                    "target snow density (particles' mass / region volume), met within 1%"),
                particle_material_key(),
                key("method", string, "", "\"deposition\"", {},
                    "\"deposition\" (drop and roll: solid fraction about 0.58 in the bulk, 535 kg/m3) or "
                    "\"settling\" (frictionless spheres settled under their weight: a random close packing, about "
                    "0.63, 580 kg/m3; the paper's 570 kg/m3 needs it); with sizes or lognormal only \"settling\", "
                    "the default there"),
                key("seed", integer, "-", "1", at_least(0), "random seed of the deposition and the removal"),
                key("bond_distance", number, "-", "1.1", between(1, true, 2, true),
                    "bonding distance in diameters (several sizes: a multiple of each pair's Ri + Rj, as sim:bond's "
                    "distance): centres closer than this are neighbours, and the neighbour graph stays connected")},
               "a group {first, count, density, target_density, solid_fraction, coordination, deposited, removed} "
               "(kg/m^3; coordination: mean neighbours within bond_distance; deposited: spheres before removal)"});

  s.push_back({"sim:bond",
               "Bonds every pair of the group's particles closer than `distance` diameters (sintered snow): "
               "Potyondy-Cundall parallel bonds that break when the normal or shear stress reaches its "
               "strength (docs/model.md). Prints `bond: N bonds, ...`.",
               {key("particles", table, "", required, {}, "a particle group {first, count} (sim:pack, sim:lattice, ...)"),
                key("distance", number, "-", "1.1", between(1, false, 3, true),
                    "bonding distance as a multiple of each pair's contact distance Ri + Rj (the paper: 1.1 "
                    "diameters for its equal spheres)"),
                key("ratio", number, "-", required, between(0, false, 1, true),
                    "bond radius / the smaller particle's radius (the paper: 0.05 - 0.5)"),
                physical_key("young", number, "Pa", "9e10", above(0), between(1, true, 1e14, true),
                    "bond Young's modulus Eb: kn = Eb / L per bond, L its rest length (the paper's Table 1: "
                    "90 GPa; docs/model.md)"),
                key("stiffness", number, "N/m^3", "(young / L)", above(0),
                    "normal stiffness per area kn, the same for every bond, instead of young"),
                key("poisson", number, "-", "0.3", between(-1, false, 0.5, false), "sets ks = kn / (2 (1 + poisson))"),
                key("strength", number, "Pa", "2e6", above(0), "normal (tensile) strength (the paper: 2 MPa, ice)"),
                key("shear_strength", number, "Pa", "2e6", above(0), "shear strength"),
                key("damping", number, "-", "0", between(0, true, 1, true),
                    "viscous damping of the bond springs, fraction of critical"),
                key("compression_breaks", boolean, "-", "false", {},
                    "count compressive normal stress toward failure (|Fn|, as the paper's code did)"),
                key("relaxation_time", number, "s", "0", at_least(0),
                    "> 0: the bonds' loads relax with this time constant (a Maxwell element; the paper's code: "
                    "2e-5 s, x 0.995 per 1e-7 s step: docs/model.md); 0: elastic"),
                key("law", string, "", "\"parallel_bond\"", {}, "bond law plugin")},
               "the number of bonds made"});

  s.push_back({"sim:read_packing",
               "Adds the spheres of a CSV packing file (from micro-tomography, another generator, ...).",
               {key("file", string, "", required, {},
                    "CSV with a header naming x, y, z, radius (m; other columns ignored), one sphere per line; "
                    "relative to the working directory"),
                particle_material_key()},
               "a group {first, count}"});

  s.push_back({"sim:plane",
               "Adds a plane wall, infinite or a rectangle.",
               {key("point", vec3, "m", required, {}, "a point on the plane (the rectangle's centre)"),
                key("normal", vec3, "-", required, {}, "normal toward the particles' side"),
                key("material", material, "", required, {}, "a firn.material handle"),
                key("axis_u", vec3, "-", "(perpendicular to normal)", {}, "in-plane axis of the rectangle"),
                key("half_u", number, "m", "0", at_least(0), "half size along axis_u; 0 with half_v = 0: infinite"),
                key("half_v", number, "m", "0", at_least(0), "half size along normal x axis_u"),
                key("velocity", vec3, "m/s", "{0, 0, 0}", {}, "translation velocity"),
                key("name", string, "", "(plane N)", {}, "name in the output and the check report")},
               "a wall handle"});

  s.push_back({"sim:sink",
               "Adds a sink: every particle whose centre enters the region is removed (at the next list build), "
               "with its bonds and contacts; the record's `removed` column counts them.",
               {key("region", region, "", required, {}, "a firn.box, firn.cylinder or firn.mesh_region"),
                key("name", string, "", "(sink N)", {}, "name in messages")},
               "a sink handle: sink:removed() counts what it took"});
  s.push_back({"sink:removed", "Particles this sink removed since the start.", {}, "integer", true});

  s.push_back({"sim:insert",
               "Inserts spheres in a region as the run goes, at a rate, never overlapping what is there (LIGGGHTS's "
               "insert/rate/region): at events `every` s apart from `start`, each places the spheres the rate owes "
               "by then at random places in the region (seeded: the same spheres every run, resumed or not). A "
               "region too small for one event's spheres at a solid fraction of 0.3 is refused; one that stays full "
               "(ten events behind) stops the run.",
               {key("region", region, "", required, {}, "a firn.box, firn.cylinder or firn.mesh_region; every sphere lies inside it"),
                key("rate", number, "1/s", "(give rate or mass_rate)", above(0), "spheres per second"),
                key("mass_rate", number, "kg/s", "(give rate or mass_rate)", above(0), "mass per second"),
                diameter_key(), sizes_key(), lognormal_key(),
                particle_material_key(), velocity_key(),
                key("seed", integer, "-", "1", at_least(0), "random seed of the places"),
                key("start", number, "s", "(now)", at_least(0), "time of the first event"),
                key("until_time", number, "s", "(never)", at_least(0), "no event after this time (`until` is a Lua word)"),
                key("count", integer, "-", "(no limit)", above(0), "spheres to insert in all"),
                key("every", number, "s", "(a diameter at the insertion speed)", above(0),
                    "time between events; by default the time a sphere takes to clear its own diameter at the "
                    "velocity given, or falling from rest"),
                key("name", string, "", "(insertion N)", {}, "name in messages")},
               "an insertion handle: insertion:inserted() counts the spheres placed so far"});
  s.push_back({"insertion:inserted", "Spheres this insertion placed so far.", {}, "integer", true});

  s.push_back({"sim:cylinder",
               "Adds a cylinder wall, a container (inside) or a post (outside).",
               {key("point", vec3, "m", required, {}, "a point on the axis (centre of a finite cylinder)"),
                key("axis", vec3, "-", "{0, 0, 1}", {}, "axis direction"),
                key("radius", number, "m", required, above(0), "cylinder radius"),
                key("inside", boolean, "", "true", {}, "true: particles inside; false: outside"),
                key("half_height", number, "m", "0", at_least(0), "half length along the axis; 0: infinite"),
                key("material", material, "", required, {}, "a firn.material handle"),
                key("velocity", vec3, "m/s", "{0, 0, 0}", {}, "translation velocity"),
                key("name", string, "", "(cylinder N)", {}, "name in the output and the check report")},
               "a wall handle"});

  const std::vector<KeySpec> motion_keys = {
      key("velocity", ValueType::any, "m/s", "{0, 0, 0}", {},
          "velocity of the pivot: {x, y, z}, or function(t) returning {x, y, z} (t: simulated time, s)"),
      key("angular_velocity", ValueType::any, "rad/s", "{0, 0, 0}", {},
          "angular velocity about the pivot: {x, y, z}, or function(t) returning {x, y, z}"),
      key("servo", table, "", "(none)", {},
          "hold a force along an axis instead (a `tool servo` table); velocity's part across the axis is "
          "added (a lid following a shear frame), and angular_velocity turns it (a loaded wheel)"),
      key("stages", list, "", "(none)", {},
          "a sequence of motions, each a `tool stage` table, run in order from now; after the last the tool "
          "stands still")};
  {
    std::vector<KeySpec> keys = {
        key("mesh", string, "", required, {},
            "mesh file, any format assimp reads (STL, OBJ, PLY, ...); a relative path is looked up in the "
            "working directory, then next to the scene file"),
        key("scale", number, "-", "1", above(0), "factor on the file's coordinates (0.001 for a mesh in mm)"),
        key("rotate", vec3, "rad", "{0, 0, 0}", {},
            "rotation of the scaled mesh about its file origin: about x, then y, then z (fixed axes)"),
        key("at", vec3, "m", "{0, 0, 0}", {}, "where the file's origin goes"),
        key("material", material, "", required, {}, "a firn.material handle"),
        key("pivot", vec3, "m", "(at)", {}, "the point the tool turns about, at the start; it moves with the tool"),
        key("name", string, "", "(tool N)", {}, "name in the output (tool_NAME.pvd), records (NAME.fz) and messages")};
    keys.insert(keys.end(), motion_keys.begin(), motion_keys.end());
    s.push_back({"sim:tool",
                 "Adds a rigid tool from a triangle mesh file. It meets the particles through the scene's contact "
                 "law (faces, edges and vertices; one contact per touched surface feature), moves as told, and "
                 "adds up the force on it. With sim:output it is written as tool_NAME.pvd, with the force and "
                 "pressure per triangle. Prints `tool NAME: N triangles, size ...`.",
                 std::move(keys), "a tool handle with the methods below"});
  }
  s.push_back({"tool stage",
               "One entry of a `stages` list (sim:tool, tool:move).",
               {key("name", string, "", "(stage N)", {}, "name in messages and tool:stage()"),
                key("duration", number, "s", "(until the end)", above(0), "how long the stage lasts"),
                motion_keys[0], motion_keys[1], motion_keys[2]},
               ""});
  s.push_back({"tool servo",
               "A `servo` table: moves the tool along `axis` so that the force it exerts on the particles along "
               "the axis reaches the target, at v = clamp(gain (target - F), -max_speed, max_speed). The default "
               "gain, max_speed / (2 target), gives full speed at a 200% error (docs/model.md).",
               {key("axis", vec3, "-", required, {}, "direction the tool pushes in"),
                key("force", number, "N", "(give force or stress)", {}, "target force"),
                key("stress", number, "Pa", "(give force or stress)", {}, "target stress: force = stress x area"),
                key("area", number, "m^2", "(the tool's area seen along axis)", above(0), "area for stress"),
                key("max_speed", number, "m/s", required, above(0), "highest speed of the servo"),
                key("gain", number, "m/(s N)", "(max_speed / (2 target force))", at_least(0), "speed per newton of error")},
               ""});
  {
    std::vector<KeySpec> keys = motion_keys;
    s.push_back({"tool:move", "Replaces the tool's motion from now (same keys as in sim:tool).", std::move(keys), ""});
  }
  s.push_back({"tool:force", "Force the particles exerted on the tool at the last step.", {}, "{fx, fy, fz}, N", true});
  s.push_back({"tool:torque", "Torque of those forces about the tool's pivot at the last step.", {}, "{tx, ty, tz}, N m",
               true});
  s.push_back({"tool:mean_force",
               "Mean force and torque (about the pivot) on the tool over the steps since the last call of "
               "tool:mean_force (or the start): each call starts a new interval, so give each tool one caller.",
               {}, "{fx, fy, fz} (N), {tx, ty, tz} (N m), the number of steps averaged", true});
  s.push_back({"tool:mean_torque", "Mean torque about the pivot since the last call of tool:mean_force.", {},
               "{tx, ty, tz}, N m", true});
  s.push_back({"tool:position", "Where the tool's pivot is now.", {}, "{x, y, z}, m", true});
  s.push_back({"tool:bounds", "The tool's bounding box in the world now.", {}, "{min = {x, y, z}, max = {x, y, z}}, m",
               true});
  s.push_back({"tool:velocity", "Velocity of the pivot at the last step.", {}, "{vx, vy, vz}, m/s", true});
  s.push_back({"tool:stage", "Name of the running stage (\"done\" after the last).", {}, "string", true});
  s.push_back({"tool:name", "The tool's name.", {}, "string", true});

  s.push_back({"sim:output",
               "Writes the particles as a VTK series (particles.pvd) for ParaView, and at the same times the bonds (bonds.pvd), the tools (tool_NAME.pvd) and the walls as surfaces (walls.pvd: an infinite plane drawn across the particles, widened a little); once per simulation.",
               {key("dir", string, "", "(out/<scene file stem>)", {},
                    "output folder, relative to the working directory; firn run --out replaces it"),
                key("every", number, "s", required, above(0), "simulated time between frames"),
                list_key("fields", string, "", "(all)", "optional particle arrays besides id and radius",
                         {"velocity", "angular_velocity", "force", "material"})},
               ""});

  s.push_back({"sim:record",
               "Records a CSV table in the output folder, one row per interval.",
               {key("file", string, "", "(<scene file stem>.csv)", {}, "file name in the output folder"),
                key("every", number, "s", required, above(0), "simulated time between rows"),
                list_key("columns", ValueType::any, "", required,
                         "built-in column names, TOOL.Q for a tool (Q: fx fy fz tx ty tz, means over the "
                         "interval; x y z vx vy vz of its pivot), or {\"name\", function() return number end, "
                         "\"unit\"} (the unit optional); the CSV header adds the unit: time_s, plate_fz_N, "
                         "stress_kPa (see Column names)",
                         {"time", "step", "kinetic_energy", "max_speed", "particles", "removed", "contacts",
                          "bonds_intact", "bonds_broken"})},
               ""});

  s.push_back({"sim:every",
               "Calls a Lua function at every interval of simulated time (at t = 0 too).",
               {key("interval", number, "s", required, above(0), "simulated time between calls"),
                key("call", function, "", required, {}, "function(sim) ... end")},
               ""});

  s.push_back({"sim:run",
               "Steps the simulation for a time or a number of steps, firing outputs, records and callbacks. "
               "May be called again (stages). In `firn check` it reports what it would do instead.",
               {key("time", number, "s", "(give time or steps)", at_least(0), "simulated time to run"),
                key("steps", integer, "-", "(give time or steps)", at_least(0), "number of steps to run")},
               ""});

  s.push_back({"sim:time", "Simulated time (in `firn check`, the time the runs so far would have reached).", {},
               "number, s", true});
  s.push_back({"sim:step_count", "Steps taken so far.", {}, "integer", true});
  s.push_back({"sim:particle_count", "Number of particles.", {}, "integer", true});
  s.push_back({"sim:removed", "Particles removed since the start, by the domain's remove faces and the sinks.", {},
               "integer", true});
  s.push_back({"sim:kinetic_energy", "Translational plus rotational kinetic energy.", {}, "number, J", true});
  s.push_back({"sim:max_speed", "Highest particle speed.", {}, "number, m/s", true});
  s.push_back({"sim:particle",
               "State of one particle, numbered from 1 in the order of creation.",
               {key("number", integer, "-", required, at_least(1), "particle number")},
               "{position = {x, y, z}, velocity = {..}, angular_velocity = {..}, radius = r}", true});
  s.push_back({"sim:particles_in",
               "The particles whose centre is inside a region, in the order of creation: one query for all of "
               "them (over MPI ranks one exchange, where sim:particle is one per particle).",
               {key("region", region, "", required, {}, "a firn.box, firn.cylinder or firn.mesh_region")},
               "{count = n, number = {..}, x = {..}, y = {..}, z = {..}, radius = {..}, vx = {..}, vy = {..}, "
               "vz = {..}} (m, m/s; arrays 1 to n)"});
  s.push_back({"sim:time_step",
               "The time step and its limits.",
               {},
               "{chosen, critical, rayleigh, contact, fraction, limited_by} (s; fraction = chosen / critical)", true});
  s.push_back({"wall:force", "Force the particles exerted on the wall at the last step.", {}, "{fx, fy, fz}, N",
               true});
  s.push_back({"wall:name", "The wall's name.", {}, "string", true});
  return s;
}

// Optimal string alignment distance: edits, with a swap of neighbours as one edit.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

}  // namespace

const std::vector<FunctionSchema>& scene_schema() {
  static const std::vector<FunctionSchema> schema = build_schema();
  return schema;
}

const FunctionSchema& schema_of(std::string_view function) {
  for (const auto& f : scene_schema())
    if (f.name == function) return f;
  throw std::logic_error("scene schema has no function '" + std::string(function) + "'");
}

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
  // Short words tolerate one edit, longer ones two: enough for typos, few false friends.
  const std::size_t tolerance = word.size() <= 4 ? 1 : 2;
  std::string best;
  std::size_t best_distance = tolerance + 1;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) best_distance = d, best = c;
  }
  return best;
}

std::string unknown_name_hint(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string best = closest_match(word, candidates);
  if (!best.empty()) return " (did you mean '" + best + "'?)";
  std::string known;
  for (const auto& c : candidates) known += (known.empty() ? "" : ", ") + c;
  return " (known: " + (known.empty() ? std::string("none") : known) + ")";
}

namespace {
const std::string& literal_default(const KeySpec& key, ValueType type) {
  if (key.type != type || key.required() || key.computed_default())
    throw std::logic_error("scene schema: key '" + key.name + "' has no literal " + std::string(type_name(type)) +
                           " default");
  return key.fallback;
}
[[noreturn]] void bad_default(const KeySpec& key) {
  throw std::logic_error("scene schema: default '" + key.fallback + "' of key '" + key.name + "' does not parse");
}
double parse_double(const KeySpec& key, std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  double x = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) bad_default(key);
  return x;
}
}  // namespace

double default_number(const KeySpec& key) { return parse_double(key, literal_default(key, ValueType::number)); }

long long default_integer(const KeySpec& key) {
  const std::string& text = literal_default(key, ValueType::integer);
  long long x = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) bad_default(key);
  return x;
}

bool default_boolean(const KeySpec& key) {
  const std::string& text = literal_default(key, ValueType::boolean);
  if (text != "true" && text != "false") bad_default(key);
  return text == "true";
}

std::string default_string(const KeySpec& key) {
  const std::string& text = literal_default(key, ValueType::string);
  if (text.size() < 2 || text.front() != '"' || text.back() != '"') bad_default(key);
  return text.substr(1, text.size() - 2);
}

std::array<double, 3> default_vec3(const KeySpec& key) {
  std::string_view text = literal_default(key, ValueType::vec3);
  if (text.size() < 2 || text.front() != '{' || text.back() != '}') bad_default(key);
  text = text.substr(1, text.size() - 2);
  std::array<double, 3> v{};
  for (int k = 0; k < 3; ++k) {
    const auto comma = text.find(',');
    if ((comma == std::string_view::npos) != (k == 2)) bad_default(key);
    v[static_cast<std::size_t>(k)] = parse_double(key, text.substr(0, comma));
    if (k < 2) text.remove_prefix(comma + 1);
  }
  return v;
}

std::string format_number(double x) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, r.ptr);
}

}  // namespace firn::scene
