// A run's record (run.json), its log (log.txt) and its folder (lock, refusal, --overwrite):
// app/run_record.cpp and app/run_folder.cpp, and what the scene layer hands them.
#include "run_folder.hpp"
#include "run_record.hpp"
#include "scene_helpers.hpp"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>

using namespace firn_scene_test;
using Catch::Matchers::Contains;

namespace {

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

const firn::scene::SceneParam* param(const SceneOutcome& outcome, const std::string& name) {
  for (const auto& p : outcome.params)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace

TEST_CASE("a finished run keeps a checkpoint it did not write in its folder", "[record][checkpoint]") {
  SceneTempDir tmp;
  const fs::path foreign = tmp.path / "checkpoint.firn";
  write(foreign, "another run's resume point");
  SceneRun run("sweep_toy.lua", tmp.path);
  run.run();
  REQUIRE(fs::exists(foreign));
  CHECK(slurp(foreign) == "another run's resume point");
}

TEST_CASE("the outcome holds every parameter, whether --set gave it, and the steps", "[record]") {
  SceneTempDir tmp;
  SceneRun run("sweep_toy.lua", tmp.path, {{"layers", "2"}, {"speed", "0.25"}});
  const SceneOutcome outcome = run.run();
  REQUIRE(outcome.params.size() == 4);
  const auto* layers = param(outcome, "layers");
  REQUIRE(layers);
  CHECK(layers->type == "integer");
  CHECK(layers->value == "2");
  CHECK(layers->default_value == "1");
  CHECK(layers->from_set);
  const auto* speed = param(outcome, "speed");
  REQUIRE(speed);
  CHECK(speed->type == "number");
  CHECK(speed->value == "0.25");
  CHECK(speed->from_set);
  const auto* dt = param(outcome, "dt");
  REQUIRE(dt);
  CHECK(dt->value == "1e-07");
  CHECK_FALSE(dt->from_set);
  CHECK(outcome.steps == 1000);
  CHECK(outcome.particle_steps == 19.0 * 1000);
  CHECK(outcome.stepping_seconds > 0);
  CHECK(outcome.timestep_fraction > 0);
  CHECK(outcome.timestep_fraction < 1);
  CHECK_FALSE(outcome.blew_up);
}

TEST_CASE("a failed scene leaves in options.live what it reached", "[record]") {
  SceneTempDir tmp;
  SceneRun run("sweep_toy.lua", tmp.path, {{"dt", "1e-4"}});  // sim:run refuses the time step
  SceneOutcome live;
  run.options.live = &live;
  CHECK_THAT(run.error(), Contains("time step"));
  CHECK(param(live, "dt"));
  CHECK(live.steps == 0);
}

TEST_CASE("Lua's print goes to the scene's output stream, in order with the results", "[record]") {
  SceneTempDir tmp;
  const fs::path scene = tmp.path / "printing.lua";
  write(scene, "print('one', 2, true)\nfirn.result('x', 1.5, 'm')\nprint('three')\n");
  SceneRun run("sweep_toy.lua", tmp.path / "out");
  run.options.path = scene;
  run.run();
  CHECK(run.printed.str() == "one\t2\ttrue\nresult x = 1.5 m\nthree\n");
}

TEST_CASE("run.json: written running, then with the outcome; read back by read_run_results", "[record]") {
  SceneTempDir tmp;
  fs::create_directories(tmp.path);
  firn::app::RunStart start;
  start.argv = {"firn", "run", "scene.lua", "--set", "a=1"};
  start.scene = "scene.lua";
  start.dir = tmp.path;
  start.sets = {{"a", "1"}};
  start.threads = 3;
  firn::app::RunRecord record(start);
  firn::app::RunResults running = firn::app::read_run_results(tmp.path);
  CHECK(running.status == "running");
  CHECK_FALSE(running.exit_status);
  CHECK(running.pid == static_cast<long>(::getpid()));
  CHECK_FALSE(running.wall_s);

  SceneOutcome outcome;
  outcome.results = {{"strength", 11.968963246, "kPa", "1 kPa to 10 kPa"},
                     {"ratio", std::numeric_limits<double>::quiet_NaN(), "-", ""},
                     {"far", -std::numeric_limits<double>::infinity(), "m", ""}};
  outcome.params = {{"a", "integer", "1", "0", true}};
  outcome.steps = 500;
  outcome.particle_steps = 5000;
  outcome.stepping_seconds = 0.5;
  outcome.timestep_fraction = 0.5;
  record.finish(1, "failed", "scene.lua:3: bad\nsecond line", outcome);
  const firn::app::RunResults done = firn::app::read_run_results(tmp.path);
  CHECK(done.status == "failed");
  REQUIRE(done.exit_status);
  CHECK(*done.exit_status == 1);
  CHECK(done.reason == "scene.lua:3: bad\nsecond line");
  CHECK(done.steps == 500);
  REQUIRE(done.particle_steps_per_s);
  CHECK(*done.particle_steps_per_s == 10000.0);
  REQUIRE(done.timestep_fraction);
  CHECK(*done.timestep_fraction == 0.5);
  REQUIRE(done.wall_s);
  CHECK(*done.wall_s >= 0);
  REQUIRE(done.results.size() == 3);
  CHECK(done.results[0].value == 11.968963246);  // the same double, not a rounded print
  CHECK(done.results[0].unit == "kPa");
  CHECK(done.results[0].paper == "1 kPa to 10 kPa");
  CHECK(std::isnan(done.results[1].value));
  CHECK(done.results[1].paper.empty());
  CHECK(done.results[2].value == -std::numeric_limits<double>::infinity());
  const std::string text = slurp(tmp.path / "run.json");
  CHECK_THAT(text, Contains("\"set\": true"));
  CHECK_THAT(text, Contains("\"threads\": 3"));
  CHECK_THAT(text, Contains("\"ranks\": 1"));
  CHECK_FALSE(fs::exists(tmp.path / "run.json.tmp"));
}

TEST_CASE("run.json takes text that is not UTF-8", "[record]") {
  SceneTempDir tmp;
  fs::create_directories(tmp.path);
  firn::app::RunStart start;
  start.argv = {"firn", "run", "sc\xe9ne.lua"};  // Latin-1
  start.dir = tmp.path;
  firn::app::RunRecord record(start);
  CHECK(firn::app::read_run_results(tmp.path).status == "running");
  CHECK_THAT(slurp(tmp.path / "run.json"), Contains("sc\xef\xbf\xbdne.lua"));
}

TEST_CASE("read_run_results names the file it cannot read", "[record]") {
  SceneTempDir tmp;
  fs::create_directories(tmp.path);
  CHECK_THROWS_WITH(firn::app::read_run_results(tmp.path), Contains((tmp.path / "run.json").string()));
  write(tmp.path / "run.json", "{ not json");
  CHECK_THROWS_WITH(firn::app::read_run_results(tmp.path), Contains("not a run record"));
  write(tmp.path / "run.json", "{\"a\": 1}");
  CHECK_THROWS_WITH(firn::app::read_run_results(tmp.path), Contains("not a run record"));
}

TEST_CASE("the output log gets both streams in the order written, the terminal each its own", "[record]") {
  SceneTempDir tmp;
  fs::create_directories(tmp.path);
  std::ostringstream terminal_out, terminal_err;
  std::streambuf* out = std::cout.rdbuf(terminal_out.rdbuf());
  std::streambuf* err = std::cerr.rdbuf(terminal_err.rdbuf());
  {
    firn::app::OutputLog log(tmp.path / "log.txt", false);
    std::cout << "result a = 1\n";
    std::cerr << "firn: progress\n";
    std::cout << 'x' << "y" << std::endl;
    std::cerr << "firn: error";
  }
  {
    firn::app::OutputLog log(tmp.path / "log.txt", true);  // a resumed run's log goes on
    std::cout << "again\n";
  }
  std::cout.rdbuf(out);
  std::cerr.rdbuf(err);
  CHECK(terminal_out.str() == "result a = 1\nxy\nagain\n");
  CHECK(terminal_err.str() == "firn: progress\nfirn: error");
  CHECK(slurp(tmp.path / "log.txt") == "result a = 1\nfirn: progress\nxy\nfirn: erroragain\n");
}

TEST_CASE("a folder with another run's files is refused; --overwrite removes only those", "[record][folder]") {
  SceneTempDir tmp;
  const fs::path dir = tmp.path / "out";
  fs::create_directories(dir);
  write(dir / "notes.txt", "mine");
  CHECK_NOTHROW(firn::app::prepare_run_folder(dir, false));  // no run's files

  for (const char* name : {"particles.pvd", "particles_000000.vtp", "press.csv", "run.json", "log.txt",
                           "simulation_2/particles.pvd"})
    write(dir / name, "x");
  CHECK(firn::app::run_files_in(dir).size() == 6);
  try {
    firn::app::prepare_run_folder(dir, false);
    FAIL("not refused");
  } catch (const firn::app::FolderRefused& e) {
    CHECK_THAT(e.what(), Contains(dir.string() + " holds another run's files (log.txt, particles.pvd, "
                                                 "particles_000000.vtp, press.csv and 2 more)"));
    CHECK_THAT(e.what(), Contains("--overwrite"));
    CHECK_THAT(e.what(), Contains("--out"));
  }
  write(dir / "checkpoint.firn", "resume point");
  try {
    firn::app::prepare_run_folder(dir, false);
    FAIL("not refused");
  } catch (const firn::app::FolderRefused& e) {
    CHECK_THAT(e.what(), Contains("holds the checkpoint of an unfinished run"));
    CHECK_THAT(e.what(), Contains("--resume " + dir.string()));
  }
  CHECK(fs::exists(dir / "checkpoint.firn"));
  firn::app::prepare_run_folder(dir, true);
  CHECK(firn::app::run_files_in(dir).empty());
  CHECK_FALSE(fs::exists(dir / "simulation_2"));
  CHECK(slurp(dir / "notes.txt") == "mine");
}

TEST_CASE("a folder holding only a failed run's record is used again", "[record][folder]") {
  SceneTempDir tmp;
  fs::create_directories(tmp.path);
  firn::app::RunStart start;
  start.dir = tmp.path;
  firn::app::RunRecord record(start);
  write(tmp.path / "log.txt", "firn: scene.lua:1: an error\n");
  CHECK_THROWS_AS(firn::app::prepare_run_folder(tmp.path, false), firn::app::FolderRefused);  // still "running"
  record.finish(1, "failed", "scene.lua:1: an error", SceneOutcome{});
  CHECK_NOTHROW(firn::app::prepare_run_folder(tmp.path, false));
  CHECK_FALSE(fs::exists(tmp.path / "run.json"));
}

TEST_CASE("one run at a time in a folder: the lock names the process holding it", "[record][folder]") {
  SceneTempDir tmp;
  fs::create_directories(tmp.path);
  {
    firn::app::FolderLock first(tmp.path);
    CHECK(fs::exists(tmp.path / ".firn.lock"));
    try {
      firn::app::FolderLock second(tmp.path);
      FAIL("a second lock was taken");
    } catch (const firn::app::FolderRefused& e) {
      CHECK_THAT(e.what(), Contains(tmp.path.string() + " is being written by another firn run (process " +
                                    std::to_string(::getpid()) + ")"));
    }
  }
  CHECK_FALSE(fs::exists(tmp.path / ".firn.lock"));
  CHECK_NOTHROW(firn::app::FolderLock(tmp.path));
}
