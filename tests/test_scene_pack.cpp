// sim:pack, firn.box, firn.cylinder and sim:read_packing through the scene layer
// (tests/scenes/pack.lua): the printed line, the returned group, located errors.
#include "scene_helpers.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using firn::scene::SceneError;
using firn::scene::SceneOptions;
using firn::scene::SceneOutcome;

using namespace firn_scene_test;

namespace {

struct PackLine {
  long long particles = -1;
  double density = 0, target = 0, solid_fraction = 0, coordination = 0;
};

/// The `pack: ...` lines of the printed text.
std::vector<PackLine> pack_lines(const std::string& text) {
  std::vector<PackLine> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    PackLine p;
    if (std::sscanf(line.c_str(), "pack: %lld particles, density %lf kg/m3 (target %lf), solid fraction %lf, coordination %lf",
                    &p.particles, &p.density, &p.target, &p.solid_fraction, &p.coordination) == 5)
      lines.push_back(p);
  }
  return lines;
}

}  // namespace

TEST_CASE("sim:pack packs a box and a cylinder, prints and returns the numbers", "[scene][packing]") {
  SceneTempDir out;
  fs::create_directories(out.path);
  const fs::path csv = out.path / "spheres.csv";
  std::ofstream(csv) << "x,y,z,radius\n0.1,0,0,0.4e-3\n0.1,0,0.001,0.4e-3\n0.1,0,0.002,0.4e-3\n";
  SceneRun scene("pack.lua", out.path, {{"file", csv.string()}});
  const SceneOutcome outcome = scene.run();
  const std::string text = scene.printed.str();
  INFO(text);

  const auto lines = pack_lines(text);
  REQUIRE(lines.size() == 2);
  CHECK(lines[0].particles == result(outcome, "box_count"));
  CHECK(lines[0].target == 400);
  CHECK(lines[0].density == Approx(400).epsilon(0.01));
  CHECK(lines[0].density == Approx(result(outcome, "box_density")).margin(0.05));
  CHECK(lines[0].solid_fraction == Approx(result(outcome, "box_solid_fraction")).margin(5e-4));
  CHECK(lines[0].coordination == Approx(result(outcome, "box_coordination")).margin(5e-3));
  CHECK_THAT(text, Contains("pack: " + std::to_string(lines[0].particles) + " particles, density "));
  // 400 kg/m3 of 1 mm ice spheres in 1 cm^3: 400 / (917 pi / 6 * 1e-9) / 1e6 = 833 spheres.
  CHECK(result(outcome, "box_count") == Approx(833).margin(8));
  CHECK(result(outcome, "box_solid_fraction") == Approx(400.0 / 917).epsilon(0.01));
  CHECK(result(outcome, "box_coordination") > 4);
  CHECK(result(outcome, "box_deposited") > result(outcome, "box_count"));

  CHECK(lines[1].target == 300);
  CHECK(lines[1].particles == result(outcome, "cylinder_count"));
  CHECK(result(outcome, "cylinder_density") == Approx(300).epsilon(0.01));
  CHECK(result(outcome, "read_count") == 3);
  CHECK(result(outcome, "read_radius") == 0.4e-3);
  CHECK(result(outcome, "particles") == result(outcome, "box_count") + result(outcome, "cylinder_count") + 3);
  CHECK(result(outcome, "max_speed") < 1e-9);  // contacts touch to within 1e-12 d

  SECTION("the same seed gives the same packing, another seed another one") {
    SceneRun again("pack.lua", out.path, {{"file", csv.string()}});
    CHECK(again.run().results.size() == outcome.results.size());
    CHECK(again.printed.str() == text);
    SceneRun other("pack.lua", out.path, {{"seed", "4"}});
    other.run();
    CHECK(pack_lines(other.printed.str())[0].coordination != lines[0].coordination);
  }
  SECTION("method = \"settling\" packs denser than the deposition reaches, without overlap") {
    SceneRun settled("pack.lua", out.path, {{"method", "settling"}, {"density", "510"}});
    const SceneOutcome denser = settled.run();
    const auto packed = pack_lines(settled.printed.str());
    REQUIRE(packed.size() == 2);
    CHECK(packed[0].density == Approx(510).epsilon(0.01));
    CHECK_THAT(settled.printed.str(), Contains("(settled)"));
    CHECK(result(denser, "max_speed") < 1e-9);  // the settled spheres keep 0.2 % of a diameter apart or more
  }
  SECTION("firn check packs too and counts the particles") {
    SceneRun check("pack.lua", out.path, {}, true);
    check.run();
    const auto checked = pack_lines(check.printed.str());
    REQUIRE(checked.size() == 2);
    CHECK_THAT(check.printed.str(),
               Contains("particles: " + std::to_string(checked[0].particles + checked[1].particles) + " (materials: ice)"));
  }
}

TEST_CASE("sim:pack and sim:read_packing errors name the line and the limit", "[scene][packing]") {
  SceneTempDir out;
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "too_dense"}}).error(),
             Contains("pack.lua:14: sim:pack: target 600 kg/m3 is above the"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "too_dense"}}).error(), Contains("kg/m3 the deposition reached in this region"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "not_a_region"}}).error(),
             Contains("pack.lua:15: sim:pack: key 'region' must be a region (made by firn.box, firn.cylinder or firn.mesh_region)"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "typo"}}).error(),
             Contains("pack.lua:16: sim:pack: unknown key 'densty' (did you mean 'density'?)"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "flat_box"}}).error(),
             Contains("pack.lua:17: firn.box: key 'max' must be greater than key 'min' in every coordinate"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "region_field"}}).error(), Contains("a box region has no field 'radius'"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "bad_method"}}).error(),
             Contains("pack.lua:19: sim:pack: key 'method' = \"pour\" is not a packing method: use \"deposition\" or \"settling\""));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"density", "520"}}).error(),
             Contains("settle the packing (method = \"settling\", denser)"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"density", "2000"}}).error(), Contains("pack.lua:21: sim:pack: target 2000 kg/m3"));
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"file", "/no/such/spheres.csv"}}).error(),
             Contains("sim:read_packing: packing file '/no/such/spheres.csv': cannot open it"));
  fs::create_directories(out.path);
  const fs::path bad = out.path / "bad.csv";
  std::ofstream(bad) << "x,y,z,radius\n0,0,0,1e-3\n0,0,oops,1e-3\n";
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"file", bad.string()}}).error(),
             Contains("sim:read_packing: " + bad.string() + ":3: column 3 is not a finite number: 'oops'"));
}

TEST_CASE("sim:pack packs spheres of several sizes by settling", "[scene][packing][sizes]") {
  SceneTempDir out;
  SceneRun scene("pack.lua", out.path, {{"case", "sizes"}});
  const SceneOutcome outcome = scene.run();
  INFO(scene.printed.str());
  CHECK(result(outcome, "mix_density") == Approx(400).epsilon(0.01));
  // Half the mass each: 8 small spheres to a large one by number (the walls shift it a little).
  const double small = result(outcome, "mix_small"), large = result(outcome, "mix_count") - small;
  CHECK(small / large == Approx(8.0).epsilon(0.25));
  CHECK(result(outcome, "max_speed") < 1e-9);  // no overlaps: nothing moves
  CHECK_THAT(SceneRun("pack.lua", out.path, {{"case", "sizes_deposition"}}).error(),
             Contains("sim:pack: spheres of several sizes are packed by settling: give method = \"settling\""));
}

TEST_CASE("sim:pack fills a closed mesh read with firn.mesh_region", "[scene][packing][mesh]") {
  SceneTempDir out;
  SceneRun scene("pack_mesh.lua", out.path);
  const SceneOutcome outcome = scene.run();
  INFO(scene.printed.str());
  // tests/data/meshes/box.stl: the cube [-0.01, 0.01]^3 m, moved up by 0.01 m.
  CHECK(result(outcome, "region_volume") == Approx(8e-6).epsilon(1e-6));  // STL holds floats
  CHECK(result(outcome, "region_triangles") == 12);
  // 350 kg/m3 of 1 mm ice spheres in 8 cm^3: 350 / 917 / (pi / 6 * 1e-9) * 8e-6 = 5,831.
  CHECK(result(outcome, "count") == Approx(5831).epsilon(0.01));
  CHECK(result(outcome, "lowest") >= 0.0005 - 1e-9);
  CHECK(result(outcome, "highest") <= 0.0195 + 1e-9);
  CHECK_THAT(SceneRun("pack_mesh.lua", out.path, {{"case", "open"}}).error(),
             Contains("pack_mesh.lua:6: firn.mesh_region: key 'mesh': region") &&
                 Contains("the mesh is not closed"));
}
