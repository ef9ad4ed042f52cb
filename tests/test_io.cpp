// Output: .vtp frames read back through VTK, the .pvd index, CSV tables, atomic writes.
#include <firn/io.hpp>

#include <catch2/catch.hpp>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkAbstractArray.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkObject.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkVariant.h>
#include <vtkXMLPolyDataReader.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>

namespace fs = std::filesystem;
using firn::Vec3;

namespace {

// A fresh directory under the system temp dir, removed when the test ends.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("firn_test_io_" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = s.find(what); pos != std::string::npos; pos = s.find(what, pos + what.size())) ++n;
  return n;
}

bool any_tmp_file(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().string().find(".tmp") != std::string::npos) return true;
  return false;
}

// Values chosen to need all 17 digits, so any loss of precision shows.
firn::ParticleStore make_store(int n, int frame) {
  firn::ParticleStore p;
  std::mt19937_64 rng(1234 + frame);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    p.add(x, 0.01 + 0.001 * std::abs(u(rng)), 400.0, i % 3, Vec3(u(rng), u(rng), u(rng)),
          Vec3(u(rng), u(rng), u(rng)));
    p.force.back() = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
  }
  return p;
}

void check_vectors(vtkPointData* pd, const char* name, const firn::Vec3Array& v) {
  INFO("array " << name);
  vtkDataArray* a = pd->GetArray(name);
  REQUIRE(a != nullptr);
  REQUIRE(a->GetNumberOfComponents() == 3);
  REQUIRE(a->GetNumberOfTuples() == static_cast<vtkIdType>(v.size()));
  REQUIRE(a->GetDataType() == VTK_DOUBLE);
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c) REQUIRE(a->GetComponent(static_cast<vtkIdType>(i), c) == v[i][c]);
}

}  // namespace

TEST_CASE("particle frames round-trip exactly through the VTK reader", "[io]") {
  TempDir tmp;
  const fs::path out = tmp.path / "sub" / "dir";  // the writer creates missing folders
  const int n = 50;
  const double times[] = {0.0, 0.1, 1.0 / 3.0};
  std::vector<firn::ParticleStore> stores;
  {
    firn::io::ParticleSeriesWriter w(out, "snow");
    for (int f = 0; f < 3; ++f) {
      stores.push_back(make_store(n, f));
      const fs::path file = w.write(stores.back(), times[f]);
      CHECK(file == out / ("snow_00000" + std::to_string(f) + ".vtp"));
      CHECK(fs::exists(file));
    }
    CHECK(w.frames() == 3);
  }
  CHECK_FALSE(any_tmp_file(tmp.path));

  for (int f = 0; f < 3; ++f) {
    const auto& p = stores[static_cast<std::size_t>(f)];
    vtkNew<vtkXMLPolyDataReader> r;
    r->SetFileName((out / ("snow_00000" + std::to_string(f) + ".vtp")).c_str());
    r->Update();
    vtkPolyData* pd = r->GetOutput();
    REQUIRE(pd->GetNumberOfPoints() == n);
    REQUIRE(pd->GetNumberOfCells() == n);
    REQUIRE(pd->GetNumberOfVerts() == n);
    REQUIRE(pd->GetPoints()->GetDataType() == VTK_DOUBLE);
    for (vtkIdType i = 0; i < n; ++i) {
      double x[3];
      pd->GetPoint(i, x);
      for (int c = 0; c < 3; ++c) REQUIRE(x[c] == p.position[static_cast<std::size_t>(i)][c]);
    }
    vtkPointData* data = pd->GetPointData();
    CHECK(data->GetNumberOfArrays() == 6);
    check_vectors(data, "velocity", p.velocity);
    check_vectors(data, "angular_velocity", p.angular_velocity);
    check_vectors(data, "force", p.force);
    vtkDataArray* id = data->GetArray("id");
    vtkDataArray* radius = data->GetArray("radius");
    vtkDataArray* material = data->GetArray("material");
    REQUIRE(id);
    REQUIRE(radius);
    REQUIRE(material);
    CHECK(id->GetDataTypeSize() == 8);
    CHECK(radius->GetDataType() == VTK_DOUBLE);
    CHECK(material->GetDataTypeSize() == 4);
    for (vtkIdType i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      REQUIRE(static_cast<std::int64_t>(id->GetTuple1(i)) == p.id[k]);
      REQUIRE(radius->GetTuple1(i) == p.radius[k]);
      REQUIRE(static_cast<int>(material->GetTuple1(i)) == p.material[k]);
    }
  }

  const std::string pvd = slurp(out / "snow.pvd");
  CHECK(pvd.rfind("<?xml version=\"1.0\"?>", 0) == 0);
  CHECK(count(pvd, "<DataSet ") == 3);
  CHECK(pvd.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"snow_000000.vtp\"/>") != std::string::npos);
  CHECK(pvd.find("<DataSet timestep=\"0.1\" group=\"\" part=\"0\" file=\"snow_000001.vtp\"/>") != std::string::npos);
  // 1/3 must come back as exactly the same double
  const auto at = pvd.find("file=\"snow_000002.vtp\"");
  REQUIRE(at != std::string::npos);
  const auto ts = pvd.rfind("timestep=\"", at) + 10;
  CHECK(std::stod(pvd.substr(ts, pvd.find('"', ts) - ts)) == 1.0 / 3.0);
  CHECK(pvd.find("</Collection>\n</VTKFile>") != std::string::npos);
}

TEST_CASE("ParticleFields leaves optional arrays out", "[io]") {
  TempDir tmp;
  firn::io::ParticleFields fields;
  fields.angular_velocity = false;
  fields.force = false;
  firn::io::ParticleSeriesWriter w(tmp.path, "p", fields);
  const fs::path file = w.write(make_store(5, 0), 0.5);
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(file.c_str());
  r->Update();
  vtkPointData* data = r->GetOutput()->GetPointData();
  CHECK(data->GetNumberOfArrays() == 4);
  CHECK(data->GetArray("velocity"));
  CHECK(data->GetArray("material"));
  CHECK_FALSE(data->GetArray("force"));
  CHECK_FALSE(data->GetArray("angular_velocity"));
}

TEST_CASE("an empty particle store still gives a valid frame", "[io]") {
  TempDir tmp;
  firn::io::ParticleSeriesWriter w(tmp.path);
  const fs::path file = w.write(firn::ParticleStore{}, 0.0);
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(file.c_str());
  r->Update();
  CHECK(r->GetOutput()->GetNumberOfPoints() == 0);
  CHECK(fs::exists(tmp.path / "particles.pvd"));
}

TEST_CASE("ParticleSeriesWriter reports a directory it cannot create", "[io]") {
  TempDir tmp;
  firn::io::write_file_atomically(tmp.path / "a_file", "x");
  try {
    firn::io::ParticleSeriesWriter w(tmp.path / "a_file" / "out");
    FAIL("no exception");
  } catch (const firn::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains((tmp.path / "a_file" / "out").string()));
  }
}

TEST_CASE("CsvTable round trip", "[io]") {
  TempDir tmp;
  const fs::path file = tmp.path / "energy.csv";
  const std::vector<std::vector<double>> rows = {
      {0.0, 1.0 / 3.0, -2.5e-12}, {0.1, 6.02214076e23, std::nextafter(1.0, 2.0)}, {0.2, -0.0, 42.0}};
  {
    firn::io::CsvTable t(file, {"time", "kinetic", "potential"});
    for (const auto& r : rows) t.append(r);
    CHECK(t.rows() == 3);
    t.flush();
    CHECK(slurp(file).rfind("time,kinetic,potential\n", 0) == 0);
    t.append({0.3, 1.0, 2.0});  // written by the destructor
  }
  CHECK_FALSE(any_tmp_file(tmp.path));

  std::ifstream in(file);
  std::string line;
  REQUIRE(std::getline(in, line));
  CHECK(line == "time,kinetic,potential");
  std::vector<std::vector<double>> back;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) r.push_back(std::stod(cell));
    back.push_back(r);
  }
  REQUIRE(back.size() == 4);
  for (std::size_t i = 0; i < rows.size(); ++i) CHECK(back[i] == rows[i]);
  CHECK(back[3] == std::vector<double>{0.3, 1.0, 2.0});
}

TEST_CASE("CsvTable appends the new rows at a flush; a new table writes its file whole", "[io]") {
  TempDir tmp;
  const fs::path file = tmp.path / "t.csv";
  std::string expected = "time_s,x_m\n";
  {
    firn::io::CsvTable t(file, {"time_s", "x_m"});
    t.append({0.0, 0.1});
    t.flush();
    expected += "0,0.1\n";
    CHECK(slurp(file) == expected);
    // A mark only an append keeps: a rewrite of the file would drop it.
    { std::ofstream(file, std::ios::app) << "mark\n"; }
    expected += "mark\n";
    t.append({1.0 / 3.0, 2e-300});
    t.append({1.0, -0.0});
    t.flush();
    expected += "0.3333333333333333,2e-300\n1,-0\n";
    CHECK(slurp(file) == expected);
    t.flush();  // nothing new: nothing written
    CHECK(slurp(file) == expected);
  }
  CHECK(slurp(file) == expected);  // the destructor had nothing to add
  // A table made afresh over the file (a resumed run's, from its checkpoint) replaces it.
  firn::io::CsvTable again(file, {"time_s", "x_m"});
  again.append({0.0, 0.1});
  again.flush();
  CHECK(slurp(file) == "time_s,x_m\n0,0.1\n");
  CHECK_FALSE(any_tmp_file(tmp.path));
}

TEST_CASE("CsvTable rejects rows of the wrong width", "[io]") {
  TempDir tmp;
  firn::io::CsvTable t(tmp.path / "t.csv", {"a", "b"});
  CHECK_THROWS_AS(t.append({1.0}), firn::Error);
  CHECK_THROWS_AS(t.append({1.0, 2.0, 3.0}), firn::Error);
  CHECK_NOTHROW(t.append({1.0, 2.0}));
  CHECK(t.rows() == 1);
  CHECK_THROWS_AS(firn::io::CsvTable(tmp.path / "u.csv", {"a,b"}), firn::Error);
}

TEST_CASE("CsvTable destructor does not throw when it cannot write", "[io]") {
  TempDir tmp;
  auto t = std::make_unique<firn::io::CsvTable>(tmp.path / "missing" / "t.csv", std::vector<std::string>{"a"});
  t->append({1.0});
  CHECK_THROWS_AS(t->flush(), firn::Error);
  CHECK_NOTHROW(t.reset());  // prints to stderr
}

TEST_CASE("write_file_atomically", "[io]") {
  TempDir tmp;
  const fs::path file = tmp.path / "x.txt";
  firn::io::write_file_atomically(file, "first");
  firn::io::write_file_atomically(file, "second");
  CHECK(slurp(file) == "second");
  CHECK_FALSE(fs::exists(tmp.path / "x.txt.tmp"));

  const fs::path bad = tmp.path / "no" / "such" / "dir" / "x.txt";
  try {
    firn::io::write_file_atomically(bad, "data");
    FAIL("no exception");
  } catch (const firn::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains(bad.string()));
    CHECK_THAT(e.what(), Catch::Contains("No such file or directory"));
  }
  CHECK_FALSE(any_tmp_file(tmp.path));
}

// A full disk, simulated by pointing the temporary name at /dev/full (ENOSPC on write).
TEST_CASE("a full disk is reported, not ignored", "[io]") {
  if (!fs::exists("/dev/full")) {
    WARN("no /dev/full: skipped");
    return;
  }
  TempDir tmp;
  const fs::path file = tmp.path / "x.txt";
  fs::create_symlink("/dev/full", tmp.path / "x.txt.tmp");
  try {
    firn::io::write_file_atomically(file, std::string(100000, 'x'));
    FAIL("no exception");
  } catch (const firn::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains(file.string()));
    CHECK_THAT(e.what(), Catch::Contains("No space left on device"));
  }
  CHECK_FALSE(fs::exists(file));

  firn::io::ParticleSeriesWriter w(tmp.path, "p");
  fs::create_symlink("/dev/full", tmp.path / "p_000000.vtp.tmp");
  vtkObject::GlobalWarningDisplayOff();  // the failure is expected: keep VTK's error log quiet
  try {
    w.write(make_store(50, 0), 0.0);
    vtkObject::GlobalWarningDisplayOn();
    FAIL("no exception");
  } catch (const firn::Error& e) {
    vtkObject::GlobalWarningDisplayOn();
    CHECK_THAT(e.what(), Catch::Contains((tmp.path / "p_000000.vtp").string()));
    CHECK_THAT(e.what(), Catch::Contains("No space left on device"));
  }
  CHECK(w.frames() == 0);
  CHECK_FALSE(fs::exists(tmp.path / "p_000000.vtp"));
  CHECK_FALSE(fs::exists(tmp.path / "p.pvd"));
}

TEST_CASE("bond frames are lines with their state, broken bonds kept", "[io][bonds]") {
  TempDir tmp;
  firn::ParticleStore p = make_store(4, 0);
  firn::BondStore bonds;
  firn::BondParameters params;
  bonds.add(0, 1, 1e-3, 0.01, params);
  bonds.add(2, 1, 1e-3, 0.01, params);  // stored with first < second
  bonds.add(3, 2, 1e-3, 0.01, params);
  bonds.broken[1] = 1;
  bonds.break_time[1] = 0.25;
  bonds.normal_force[0] = -3.5;
  bonds.shear_force[2] = Vec3(3, 4, 0);
  const std::vector<int> intact{1, 1, 1, 1};

  firn::io::BondSeriesWriter bw(tmp.path, "bonds");
  const fs::path frame = bw.write(p, bonds, 0.5);
  firn::io::ParticleSeriesWriter pw(tmp.path, "particles");
  const fs::path pframe = pw.write(p, 0.5, &intact);
  CHECK_FALSE(any_tmp_file(tmp.path));
  CHECK(count(slurp(tmp.path / "bonds.pvd"), "<DataSet") == 1);

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(frame.c_str());
  reader->Update();
  vtkPolyData* pd = reader->GetOutput();
  REQUIRE(pd->GetNumberOfLines() == 3);
  REQUIRE(pd->GetNumberOfPoints() == 6);
  double end[3];
  pd->GetPoint(2, end);  // bond 1's first end is particle 1 (the smaller index)
  CHECK(Vec3(end[0], end[1], end[2]) == p.position[1]);
  vtkCellData* cd = pd->GetCellData();
  for (const char* name : {"broken", "break_time", "stress_ratio", "normal_force", "shear_force", "twist_moment",
                           "bend_moment", "radius"})
    CHECK(cd->GetArray(name) != nullptr);
  CHECK(cd->GetArray("broken")->GetComponent(1, 0) == 1.0);
  CHECK(cd->GetArray("broken")->GetComponent(0, 0) == 0.0);
  CHECK(cd->GetArray("break_time")->GetComponent(1, 0) == 0.25);
  CHECK(cd->GetArray("normal_force")->GetComponent(0, 0) == -3.5);
  CHECK(cd->GetArray("shear_force")->GetComponent(2, 0) == 5.0);
  CHECK(cd->GetArray("radius")->GetComponent(0, 0) == params.radius_ratio * 0.01);

  vtkNew<vtkXMLPolyDataReader> preader;
  preader->SetFileName(pframe.c_str());
  preader->Update();
  REQUIRE(preader->GetOutput()->GetPointData()->GetArray("intact_bonds") != nullptr);
  CHECK(preader->GetOutput()->GetPointData()->GetArray("intact_bonds")->GetComponent(3, 0) == 1.0);
}

TEST_CASE("walls are written as surfaces: rectangles and cylinder mantles in place", "[io][walls]") {
  TempDir tmp;
  std::vector<firn::Wall> walls(4);
  walls[0].name = "floor";  // infinite: drawn across the extent's footprint
  walls[0].plane.point = Vec3(0, 0, 0);
  walls[0].plane.normal = Vec3::UnitZ();
  walls[0].force = Vec3(0, 0, -2.5);
  walls[1].name = "side";  // infinite, normal along its default axis_u: another in-plane axis
  walls[1].plane.point = Vec3(1, 0, 0);
  walls[1].plane.normal = Vec3(-1, 0, 0);
  walls[2].name = "lid";  // finite: its own rectangle
  walls[2].plane.point = Vec3(0, 0, 2);
  walls[2].plane.normal = Vec3(0, 0, -1);
  walls[2].plane.half_u = 0.25;
  walls[2].plane.half_v = 0.5;
  walls[3].kind = firn::Wall::Kind::cylinder;  // infinite along z: as long as the extent
  walls[3].cylinder.point = Vec3(0, 0, 1);
  walls[3].cylinder.axis = Vec3::UnitZ();
  walls[3].cylinder.radius = 0.75;
  const Vec3 lo(-1, -2, -0.5), hi(1, 2, 3);

  firn::io::WallSeriesWriter writer(tmp.path);
  const fs::path frame = writer.write(walls, lo, hi, 0.125);
  CHECK(frame.filename() == "walls_000000.vtp");
  CHECK(count(slurp(tmp.path / "walls.pvd"), "<DataSet") == 1);
  CHECK_FALSE(any_tmp_file(tmp.path));

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(frame.c_str());
  reader->Update();
  vtkPolyData* pd = reader->GetOutput();
  REQUIRE(pd->GetNumberOfPolys() == 3 + 64);
  REQUIRE(pd->GetNumberOfPoints() == 3 * 4 + 2 * 64);
  const auto point = [&](vtkIdType k) {
    double x[3];
    pd->GetPoint(k, x);
    return Vec3(x[0], x[1], x[2]);
  };
  // The floor covers the extent's x-y rectangle at z = 0.
  for (vtkIdType k = 0; k < 4; ++k) {
    const Vec3 x = point(k);
    CHECK(x.z() == 0.0);
    CHECK(std::abs(std::abs(x.x()) - 1.0) < 1e-12);
    CHECK(std::abs(std::abs(x.y()) - 2.0) < 1e-12);
  }
  // The side wall lies in x = 1 and spans the extent's y and z.
  double y0 = 1e9, y1 = -1e9, z0 = 1e9, z1 = -1e9;
  for (vtkIdType k = 4; k < 8; ++k) {
    const Vec3 x = point(k);
    CHECK(std::abs(x.x() - 1.0) < 1e-12);
    y0 = std::min(y0, x.y()), y1 = std::max(y1, x.y()), z0 = std::min(z0, x.z()), z1 = std::max(z1, x.z());
  }
  CHECK(y0 == Approx(-2.0));
  CHECK(y1 == Approx(2.0));
  CHECK(z0 == Approx(-0.5));
  CHECK(z1 == Approx(3.0));
  // The lid is its own 0.5 x 1 rectangle at z = 2, whatever the extent.
  for (vtkIdType k = 8; k < 12; ++k) {
    const Vec3 x = point(k);
    CHECK(x.z() == 2.0);
    CHECK(std::abs(std::abs(x.x()) - 0.25) < 1e-12);
    CHECK(std::abs(std::abs(x.y()) - 0.5) < 1e-12);
  }
  // The cylinder's points lie on its radius, from the extent's bottom to its top.
  for (vtkIdType k = 12; k < pd->GetNumberOfPoints(); ++k) {
    const Vec3 x = point(k);
    CHECK(std::hypot(x.x(), x.y()) == Approx(0.75));
    CHECK((std::abs(x.z() + 0.5) < 1e-12 || std::abs(x.z() - 3.0) < 1e-12));
  }
  vtkCellData* cd = pd->GetCellData();
  REQUIRE(cd->GetArray("wall") != nullptr);
  REQUIRE(cd->GetArray("force") != nullptr);
  CHECK(cd->GetArray("wall")->GetComponent(0, 0) == 0.0);
  CHECK(cd->GetArray("wall")->GetComponent(2, 0) == 2.0);
  CHECK(cd->GetArray("wall")->GetComponent(66, 0) == 3.0);
  CHECK(cd->GetArray("force")->GetComponent(0, 2) == -2.5);
  REQUIRE(pd->GetFieldData()->GetAbstractArray("wall_names") != nullptr);
  CHECK(pd->GetFieldData()->GetAbstractArray("wall_names")->GetVariantValue(3).ToString() == "wall 3");
  CHECK(pd->GetFieldData()->GetAbstractArray("wall_names")->GetVariantValue(0).ToString() == "floor");
}
