// The scene layer: Lua scenes in tests/scenes run, write their files, report
// results; bad scenes stop with a message naming file, line and key.
#include "scene/schema.hpp"
#include "scene_helpers.hpp"

#include <catch2/catch.hpp>

#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <fstream>
#include <random>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using firn::scene::SceneError;
using firn::scene::SceneOptions;
using firn::scene::SceneOutcome;

using namespace firn_scene_test;

namespace {

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

TEST_CASE("scene schema: every key documented, literal defaults parse", "[scene]") {
  using namespace firn::scene;
  std::set<std::string> names;
  for (const auto& f : scene_schema()) {
    INFO(f.name);
    CHECK(names.insert(f.name).second);
    CHECK_FALSE(f.summary.empty());
    for (const auto& k : f.keys) {
      INFO(k.name);
      CHECK_FALSE(k.meaning.empty());
      if (k.required() || k.computed_default()) continue;
      switch (k.type) {
        case ValueType::number: CHECK(k.range.contains(default_number(k))); break;
        case ValueType::integer: CHECK(k.range.contains(static_cast<double>(default_integer(k)))); break;
        case ValueType::boolean: CHECK_NOTHROW(default_boolean(k)); break;
        case ValueType::string: CHECK_NOTHROW(default_string(k)); break;
        case ValueType::vec3: CHECK_NOTHROW(default_vec3(k)); break;
        default: break;
      }
    }
  }
  CHECK(schema_of("sim:lattice").find("radius")->range.text() == "> 0");
  CHECK(schema_of("sim:lattice").find("radius")->physical.text() == "in (0, 10]");
  CHECK(schema_of("firn.material").find("poisson")->range.text() == "in (-1, 0.5)");
  CHECK(schema_of("firn.material").find("restitution")->range.text() == "in (0, 1]");
}

TEST_CASE("closest_match suggests near misses only", "[scene]") {
  using firn::scene::closest_match;
  const std::vector<std::string> keys{"density", "young", "poisson", "friction", "restitution"};
  CHECK(closest_match("densty", keys) == "density");
  CHECK(closest_match("yuong", keys) == "young");
  CHECK(closest_match("Poisson", keys) == "poisson");
  CHECK(closest_match("colour", keys).empty());
}

TEST_CASE("a good scene runs two stages and writes its results, CSV and VTK series", "[scene]") {
  SceneTempDir out;
  SceneRun scene("small.lua", out.path);
  const SceneOutcome outcome = scene.run();

  CHECK(outcome.steps == 10000);
  CHECK(result(outcome, "steps") == 10000);
  CHECK(result(outcome, "time") == Approx(1e-3));
  CHECK(result(outcome, "particles") == 29);
  CHECK(result(outcome, "calls") == 11);  // t = 0, 1e-4, ..., 1e-3: the stage boundary once
  CHECK(result(outcome, "mover_x") == Approx(-5e-3 + 0.1 * 1e-3).epsilon(1e-6));  // numbers survive re-sorting
  CHECK_THAT(scene.printed.str(), Contains("result mover_x = -0.0049 m   (paper: -5e-3 m + 0.1 m/s x time)"));
  CHECK_THAT(scene.printed.str(), Contains("result time = 0.001 s\n"));
  CHECK_THAT(scene.progress.str(), Contains("ran 5000 steps"));
  REQUIRE(outcome.output_dirs == std::vector<fs::path>{out.path});

  const auto csv = lines_of(out.path / "small.csv");
  REQUIRE(csv.size() == 12);  // header and t = 0, 1e-4, ..., 1e-3
  CHECK(csv[0] == "time_s,step,kinetic_energy_J,max_speed_m_per_s,particles,contacts,floor_fz_N");
  CHECK_THAT(csv[11], Contains(",10000,"));

  const auto pvd = lines_of(out.path / "particles.pvd");
  CHECK(std::count_if(pvd.begin(), pvd.end(), [](const std::string& l) { return l.find("<DataSet") != l.npos; }) ==
        6);  // t = 0, 2e-4, ..., 1e-3
  const fs::path last = out.path / "particles_000005.vtp";
  REQUIRE(fs::exists(last));
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(last.c_str());
  reader->Update();
  vtkPolyData* frame = reader->GetOutput();
  CHECK(frame->GetNumberOfPoints() == 29);
  CHECK(frame->GetPointData()->HasArray("velocity"));
  CHECK(frame->GetPointData()->HasArray("force"));
  CHECK_FALSE(frame->GetPointData()->HasArray("angular_velocity"));  // not in the scene's fields
}

TEST_CASE("a second simulation of a scene writes into its own folder", "[scene]") {
  SceneTempDir out;
  SceneRun scene("two_simulations.lua", out.path);
  const SceneOutcome outcome = scene.run();
  CHECK(result(outcome, "steps_1") == 10);
  CHECK(result(outcome, "steps_2") == 10);
  CHECK(outcome.output_dirs == std::vector<fs::path>{out.path, out.path / "simulation_2"});
  for (const auto& dir : outcome.output_dirs) {
    CHECK(fs::exists(dir / "particles.pvd"));
    CHECK(lines_of(dir / "two_simulations.csv").size() == 3);  // header, t = 0 and 1e-6
  }
}

TEST_CASE("firn check reports the plan, steps nothing and writes nothing", "[scene]") {
  SceneTempDir out;
  SceneRun scene("small.lua", out.path, {}, true);
  const SceneOutcome outcome = scene.run();
  const std::string report = scene.printed.str();
  CHECK(outcome.steps == 0);
  CHECK(outcome.results.empty());
  CHECK_FALSE(fs::exists(out.path));
  CHECK_THAT(report, Contains("small.lua:36: sim:run, simulation 1, run 1"));
  CHECK_THAT(report, Contains("particles: 29 (materials: ice), bonds: 0"));
  CHECK_THAT(report, Contains("walls: 2 (floor, cylinder 1), tools: 0"));
  CHECK_THAT(report, Contains("contact law: hertz_mindlin with rolling = \"epsd\""));
  CHECK_THAT(report, Contains("time step: 1e-07 s = "));
  CHECK_THAT(report, Contains("limited by rayleigh"));
  CHECK_THAT(report, Contains("run: 0.0005 s = 5000 steps, t = 0 to 0.0005 s"));
  CHECK_THAT(report, Contains("run: 0.0005 s = 5000 steps, t = 0.0005 to 0.001 s"));
  CHECK_THAT(report, Contains("every 0.0002 s, 3 frames (id, radius, velocity, force)"));
  CHECK_THAT(report, Contains("small.csv every 0.0001 s, 6 rows"));
  CHECK_THAT(report, Contains("small.csv every 0.0001 s, 5 rows"));
  CHECK_THAT(report, Contains("plugins loaded: hertz_mindlin ("));
  CHECK_THAT(report, Contains("results it reports: mover_x, time, steps"));
  CHECK_THAT(report, Contains("check: ok, 1 simulation(s), 2 run(s), 10000 steps in all"));
}

TEST_CASE("firn.params: defaults, and --set converted to the default's type", "[scene]") {
  SceneTempDir out;
  SECTION("defaults") {
    SceneRun scene("params.lua", out.path);
    const SceneOutcome outcome = scene.run();
    CHECK(result(outcome, "count") == 3);
    CHECK(result(outcome, "scale") == 1.5);
    CHECK(result(outcome, "label_length") == 3);
    CHECK(result(outcome, "flag") == 0);
    CHECK(result(outcome, "other") == 2);
  }
  SECTION("overrides") {
    SceneRun scene("params.lua", out.path, {{"count", "7"}, {"scale", "2.5e-3"}, {"label", "hello"}, {"flag", "true"}});
    const SceneOutcome outcome = scene.run();
    CHECK(result(outcome, "count") == 7);
    CHECK(result(outcome, "count_is_integer") == 1);
    CHECK(result(outcome, "scale") == 2.5e-3);
    CHECK(result(outcome, "label_length") == 5);
    CHECK(result(outcome, "flag") == 1);
  }
  SECTION("a value that does not convert names the key") {
    CHECK_THAT(SceneRun("params.lua", out.path, {{"scale", "big"}}).error(),
               Contains("params.lua:2: firn.params: --set scale=big: parameter 'scale' is a number"));
    CHECK_THAT(SceneRun("params.lua", out.path, {{"count", "2.5"}}).error(),
               Contains("--set count=2.5: parameter 'count' is an integer"));
    CHECK_THAT(SceneRun("params.lua", out.path, {{"flag", "maybe"}}).error(),
               Contains("--set flag=maybe: parameter 'flag' is a boolean"));
  }
  SECTION("an undeclared key lists the declared ones") {
    const std::string message = SceneRun("params.lua", out.path, {{"bogus", "1"}}).error();
    CHECK_THAT(message, Contains("params.lua: --set bogus=1: no firn.params call declares 'bogus'"));
    CHECK_THAT(message, Contains("declared: count, flag, label, other, scale"));
  }
  SECTION("an undeclared key is bad usage, found at the scene's first call after firn.params") {
    SceneRun run("small.lua", out.path, {{"tme", "1"}});
    try {
      run.run();
      FAIL("small.lua ran with --set tme=1");
    } catch (const firn::scene::BadUsage& e) {
      CHECK_THAT(e.what(), Contains("small.lua: --set tme=1: no firn.params call declares 'tme' before the "
                                    "scene's set-up (did you mean 'time'?); declared: dt, label, layers, time, verbose"));
    }
    CHECK(run.progress.str().empty());  // nothing was built, packed or stepped
    CHECK_FALSE(fs::exists(out.path));
  }
}

TEST_CASE("bad scenes stop with file, line and key in the message", "[scene]") {
  struct BadScene {
    std::string file;
    std::vector<std::string> message_parts;
  };
  const std::vector<BadScene> cases{
      {"bad_unknown_key.lua",
       {"bad_unknown_key.lua:2: firn.material: unknown key 'densty' (did you mean 'density'?)"}},
      {"bad_wrong_type.lua", {"bad_wrong_type.lua:2: firn.material: key 'young' must be a number in Pa, got a string"}},
      {"bad_negative_radius.lua", {"bad_negative_radius.lua:6: sim:lattice: key 'radius' must be > 0, got -0.001 m"}},
      {"bad_poisson.lua", {"bad_poisson.lua:4: firn.material: key 'poisson' must be in (-1, 0.5), got 0.7"}},
      {"bad_timestep.lua", {"bad_timestep.lua:5: firn.simulation: key 'timestep' must be > 0, got 0 s"}},
      {"bad_bond_options.lua",
       {"bad_bond_options.lua:9: sim:bond: all bonds of a simulation share one bond law and its options",
        "compression_breaks = false, relaxation_time = 2e-05 s"}},
      {"bad_timestep_both.lua",
       {"bad_timestep_both.lua:5: firn.simulation: give key 'timestep' (s) or key 'timestep_fraction'", "not both"}},
      {"bad_missing_key.lua", {"bad_missing_key.lua:3: firn.material: missing required key 'young'"}},
      {"bad_syntax.lua", {"bad_syntax.lua:4:", "near '='"}},
      {"bad_runtime.lua", {"bad_runtime.lua:5: attempt to index a nil value"}},
      {"bad_plugin.lua",
       {"bad_plugin.lua:3: firn.simulation: contact law plugin 'no_such_law' not found", FIRN_TEST_PLUGIN_DIR}},
      {"bad_callback.lua",
       {"bad_callback.lua:5: sim:every callback, called at t = 2e-06 s (step 20): ",
        "bad_callback.lua:8: callback gave up at step 20"}},
      {"bad_record_function.lua",
       {"bad_record_function.lua:5: sim:record column 'odd', called at t = 0 s (step 0): ",
        "bad_record_function.lua:6: column gave up"}},
      {"bad_timestep_refused.lua", {"bad_timestep_refused.lua:7: sim:run: time step 0.0001 s is", "critical"}},
      {"bad_contact_option.lua",
       {"bad_contact_option.lua:3: firn.simulation: key 'contact_options'", "no option 'roling'",
        "(did you mean 'rolling'?)"}},
      {"bad_record_column.lua",
       {"bad_record_column.lua:5: sim:record:", "unknown column 'kinetic_enrgy' (did you mean 'kinetic_energy'?)"}},
  };
  for (const auto& c : cases) {
    DYNAMIC_SECTION(c.file) {
      SceneTempDir out;
      const std::string message = SceneRun(c.file, out.path).error();
      for (const auto& part : c.message_parts) CHECK_THAT(message, Contains(part));
      CHECK_FALSE(fs::exists(out.path));  // stopped before writing anything
    }
  }
}

TEST_CASE("a refused time step fails in check mode too", "[scene]") {
  SceneTempDir out;
  CHECK_THAT(SceneRun("bad_timestep_refused.lua", out.path, {}, true).error(),
             Contains("bad_timestep_refused.lua:7: sim:run: time step"));
}

TEST_CASE("a scene file that does not exist", "[scene]") {
  SceneTempDir out;
  CHECK_THAT(SceneRun("no_such_scene.lua", out.path).error(), Contains("no_such_scene.lua' does not exist"));
}
