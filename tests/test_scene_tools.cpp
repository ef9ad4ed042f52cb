// sim:tool from a scene: a mesh file pressing a bed in stages, its records and
// its .vtp series; bad meshes stop with the file, line and key.
#include "scene_helpers.hpp"

#include <catch2/catch.hpp>

#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <fstream>
#include <sstream>

using Catch::Matchers::Contains;
using namespace firn_scene_test;

namespace {

std::vector<std::vector<std::string>> read_csv(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream cells_in(line);
    for (std::string cell; std::getline(cells_in, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace

TEST_CASE("a scene's plate tool approaches, holds a servo force, lifts, and writes its series", "[scene][tools]") {
  SceneTempDir out;
  SceneRun scene("tool_press.lua", out.path);
  const SceneOutcome outcome = scene.run();
  INFO(scene.printed.str() << scene.progress.str());
  CHECK_THAT(scene.printed.str(), Contains("tool 'plate': "));
  CHECK_THAT(scene.printed.str(), Contains("2 triangles"));
  // The bed (83 spheres) creeps under the servo, so the hold falls short, by a chaotic amount: runs
  // that differ only in rounding gave 0.049 and 0.0465 N (two kernels), 0.0497 N (a fixed skin) and
  // 0.0389 N (the automatic skin: other list builds, so other re-sorts); without re-sorts the
  // automatic and the fixed skin both give 0.0476 N, bit for bit.
  CHECK(result(outcome, "hold_force") == Approx(0.05).epsilon(0.25));
  CHECK(result(outcome, "plate_z") > 0.0);

  const auto csv = read_csv(out.path / "press.csv");
  REQUIRE(csv.size() > 10);
  CHECK(csv[0] == std::vector<std::string>{"time_s", "plate_fz_N", "plate_z_m", "plate_vz_m_per_s", "contacts",
                                            "plate_mean_fz_N"});
  // The interval means of the record and of tool:mean_force agree row by row.
  for (std::size_t r = 2; r < csv.size(); ++r) CHECK(std::stod(csv[r][1]) == Approx(std::stod(csv[r][5])).margin(1e-12));
  // The plate went down at 0.1 m/s in the approach: 0.2 mm between rows.
  CHECK(std::stod(csv[1][2]) - std::stod(csv[2][2]) == Approx(2e-4).margin(1e-12));
  CHECK(std::stod(csv[2][3]) == Approx(-0.1));  // the first row is before the first step

  REQUIRE(fs::exists(out.path / "tool_plate.pvd"));
  // Frames every 0.01 s from t = 0.02 s, when sim:output was declared: frame 4 is t = 0.06 s, the end of the hold.
  const fs::path frame = out.path / "tool_plate_000004.vtp";
  REQUIRE(fs::exists(frame));
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(frame.c_str());
  reader->Update();
  vtkPolyData* pd = reader->GetOutput();
  CHECK(pd->GetNumberOfPoints() == 4);
  CHECK(pd->GetNumberOfCells() == 2);
  REQUIRE(pd->GetCellData()->HasArray("force"));
  REQUIRE(pd->GetCellData()->HasArray("pressure"));
  // The plate is pressing: its triangles carry an upward force from the bed in the hold.
  vtkDataArray* force = pd->GetCellData()->GetArray("force");
  CHECK(force->GetComponent(0, 2) + force->GetComponent(1, 2) > 0.0);
  double bounds[6];
  pd->GetBounds(bounds);
  CHECK(bounds[1] - bounds[0] == Approx(0.01));
}

TEST_CASE("bad tool meshes and motions stop the scene with file, line and key", "[scene][tools]") {
  SceneTempDir out;
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"bad_tool_mesh.lua", {"bad_tool_mesh.lua:3: sim:tool: key 'mesh': no file 'no_such_plate.stl'"}},
      {"bad_tool_format.lua", {"bad_tool_format.lua:3: sim:tool: key 'mesh': mesh file", "not_a_mesh.stl",
                               "could not be read"}},
      {"bad_tool_stage.lua",
       {"bad_tool_stage.lua:3: sim:tool: key 'stages' entry 2: key 'servo':", "'max_sped' (did you mean 'max_speed'?)"}},
  };
  for (const auto& [file, parts] : cases) {
    INFO(file);
    const std::string message = SceneRun(file, out.path).error();
    for (const auto& part : parts) CHECK_THAT(message, Contains(part));
  }
}

TEST_CASE("a mesh in millimetres read as metres, and zero-area triangles, are warned about", "[scene][tools]") {
  SceneTempDir out;
  SceneRun scene("tool_units.lua", out.path);
  scene.run();
  const std::string warnings = scene.progress.str();
  CHECK_THAT(warnings, Contains("warning: tool 'mm plate' is 7.07e+04 particle diameters across"));
  CHECK_THAT(warnings, Contains("scale = 0.001"));
  CHECK_THAT(warnings, Contains("dropped 3 zero-area triangle(s) of 5"));
}

TEST_CASE("firn.snow gives the paper's snow types and its sintering power law", "[scene][snow]") {
  SceneTempDir out;
  SceneRun scene("snow.lua", out.path);
  const std::string message = scene.error();
  CHECK_THAT(message, Contains("snow.lua:18: firn.snow.rounded: unknown key 'sintering_hour'"));
  CHECK_THAT(scene.printed.str(), Contains("result rounded_2min = 0.118107"));
  CHECK_THAT(scene.printed.str(), Contains("result rounded_16h = 0.298169"));
}
