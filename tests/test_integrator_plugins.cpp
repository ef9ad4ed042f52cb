// The integrator against analytic motion, and plugin loading (found, missing, broken).
#include "physics_helpers.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

using firn_test::ice;
using firn_test::make_simulation;
using firn::Vec3;

TEST_CASE("free fall follows x = x0 + v0 t + g t^2 / 2", "[integrator]") {
  const Vec3 g(0, 0, -9.81), v0(0.3, -0.2, 1.5), x0(0.01, 0.02, 0.5);
  auto cfg = firn_test::config(1e-4, g);
  cfg.unsafe_timestep = true;  // one particle, nothing to touch: the contact limits do not apply
  auto sim = make_simulation("hertz_mindlin", cfg);
  const auto mat = sim->materials().add(ice());
  sim->particles().add(x0, 5e-4, 917, mat, v0);
  sim->run_steps(2000);
  const double t = sim->time();
  const Vec3 expected = x0 + v0 * t + 0.5 * g * t * t;
  // Velocity Verlet integrates constant acceleration exactly, up to rounding.
  CHECK((sim->particles().position[0] - expected).norm() < 1e-12 * expected.norm() * 2000);
  CHECK((sim->particles().velocity[0] - (v0 + g * t)).norm() < 1e-12 * 2000);
}

TEST_CASE("a free spinning sphere keeps its angular momentum and energy", "[integrator]") {
  auto sim = make_simulation("hertz_mindlin", firn_test::config(5e-7));
  const auto mat = sim->materials().add(ice());
  const Vec3 w0(120.0, -35.0, 410.0);
  sim->particles().add(Vec3::Zero(), 5e-4, 917, mat, Vec3::Zero(), w0);
  const double e0 = sim->kinetic_energy();
  sim->run_steps(10000);
  CHECK((sim->particles().angular_velocity[0] - w0).norm() == Approx(0.0).margin(1e-12));
  CHECK(sim->kinetic_energy() == Approx(e0).epsilon(1e-14));
  CHECK(sim->particles().position[0].norm() == 0.0);
}

TEST_CASE("plugins are found in the search path and load only when named", "[plugins]") {
  firn::PluginRegistry registry({"/nonexistent/dir", FIRN_TEST_PLUGIN_DIR});
  const auto found = registry.discover();
  auto has = [&](const std::string& n) {
    return std::any_of(found.begin(), found.end(), [&](const firn::PluginFile& f) { return f.name == n; });
  };
  CHECK(has("hertz_mindlin"));
  CHECK(has("linear_spring_dashpot"));
  CHECK(registry.loaded().empty());  // discovering does not load
  auto law = registry.create("linear_spring_dashpot");
  CHECK(law->name() == "linear_spring_dashpot");
  CHECK(registry.loaded() == std::vector<std::string>{"linear_spring_dashpot"});
  CHECK_FALSE(registry.summary("linear_spring_dashpot").empty());
}

TEST_CASE("a missing plugin names itself and every directory searched", "[plugins]") {
  firn::PluginRegistry registry({"/nonexistent/dir", FIRN_TEST_PLUGIN_DIR});
  try {
    registry.create("hertz_mindlinn");
    FAIL("no error for a missing plugin");
  } catch (const firn::Error& e) {
    const std::string msg = e.what();
    CHECK(msg.find("'hertz_mindlinn'") != std::string::npos);
    CHECK(msg.find("firn_hertz_mindlinn.so") != std::string::npos);
    CHECK(msg.find("/nonexistent/dir") != std::string::npos);
    CHECK(msg.find(FIRN_TEST_PLUGIN_DIR) != std::string::npos);
  }
}

TEST_CASE("a broken plugin file gives an error naming the file", "[plugins]") {
  const auto dir = std::filesystem::temp_directory_path() / ("firn_broken_plugin_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "firn_broken.so") << "this is not a shared object\n";
  firn::PluginRegistry registry({dir});
  try {
    registry.create("broken");
    FAIL("no error for a broken plugin");
  } catch (const firn::Error& e) {
    const std::string msg = e.what();
    CHECK(msg.find((dir / "firn_broken.so").string()) != std::string::npos);
    CHECK(msg.find("could not be loaded") != std::string::npos);
  }
  // A real shared object without the entry point is refused too.
  std::filesystem::copy_file("/lib/x86_64-linux-gnu/libm.so.6", dir / "firn_libm.so");
  CHECK_THROWS_WITH(registry.create("libm"), Catch::Contains("has no firn_plugin_entry"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("unknown contact-law options are refused with the known ones listed", "[plugins]") {
  auto law = firn_test::registry().create("hertz_mindlin");
  CHECK_THROWS_WITH(law->configure(firn::Options{{"roling", std::string("epsd2")}}),
                    Catch::Contains("unknown option 'roling'") && Catch::Contains("rolling"));
  CHECK_THROWS_WITH(law->configure(firn::Options{{"rolling", std::string("sticky")}}),
                    Catch::Contains("unknown rolling model 'sticky'"));
  CHECK_THROWS_WITH(law->configure(firn::Options{{"rolling", 1.0}}), Catch::Contains("must be a string"));
}
