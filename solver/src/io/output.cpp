// Output files: atomic text writes, the .pvd index, .vtp particle frames and CSV tables.
#include <firn/io.hpp>

#include <tuple>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkErrorCode.h>  // only the enum (header-only); CommonMisc is not linked
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkXMLPolyDataWriter.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>
#include <numbers>
#include <system_error>

namespace firn::io {
namespace fs = std::filesystem;

namespace {

// Shortest text that parses back to exactly the same double (e.g. "0.1", not
// "0.10000000000000001"), so values survive a round trip through text.
void append_number(std::string& out, double x) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, res.ptr);
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

fs::path tmp_name(const fs::path& path) {
  fs::path tmp = path;
  tmp += ".tmp";
  return tmp;
}

void rename_into_place(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  }
}

// vtkErrorCode::GetStringFromErrorCode lives in CommonMisc, which we do not link.
std::string describe_vtk_error(unsigned long code) {
  // When a stream fails VTK stores the OS errno as the code (28 = ENOSPC, seen with /dev/full).
  if (code > 0 && code < vtkErrorCode::FirstVTKErrorCode) return std::strerror(static_cast<int>(code));
  switch (code) {
    case vtkErrorCode::NoError: return "VTK reported failure";
    case vtkErrorCode::CannotOpenFileError: return "cannot open file";
    case vtkErrorCode::OutOfDiskSpaceError: return "out of disk space";
    case vtkErrorCode::NoFileNameError: return "no file name";
    default: return "VTK error code " + std::to_string(code);
  }
}

}  // namespace

void write_file_atomically(const fs::path& path, const std::string& content) {
  const fs::path tmp = tmp_name(path);
  // C stdio rather than iostreams: fopen/fwrite/fclose reliably set errno, so the
  // message can say why (ENOENT, EACCES, ENOSPC, ...).
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw Error("cannot write " + path.string() + ": cannot create " + tmp.string() + ": " + std::strerror(errno));
  const bool written = std::fwrite(content.data(), 1, content.size(), f) == content.size();
  int err = written ? 0 : errno;
  // fclose flushes; on a full disk the error often only shows up here.
  if (std::fclose(f) != 0 && err == 0) err = errno;
  if (!written || err != 0) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error("cannot write " + path.string() + ": " + std::strerror(err != 0 ? err : EIO));
  }
  // No fsync: rename makes the file appear whole or not at all if *the process*
  // dies, which is the case we care about; durability across power loss is not.
  rename_into_place(tmp, path);
}

// ---------------------------------------------------------------------------

PvdIndex::PvdIndex(fs::path pvd_file) : file_(std::move(pvd_file)) {}

void PvdIndex::add(double time, const std::string& file) {
  if (!std::isfinite(time)) throw Error("PvdIndex: time of frame " + file + " is not finite");
  frames_.emplace_back(time, file);
  try {
    write();
  } catch (...) {
    frames_.pop_back();  // keep memory and disk in step, so a retry does not duplicate the frame
    throw;
  }
}

void PvdIndex::replace(Frames frames) {
  frames_ = std::move(frames);
  write();
}

void PvdIndex::write() const {
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& [t, name] : frames_) {
    xml += "    <DataSet timestep=\"";
    append_number(xml, t);
    xml += "\" group=\"\" part=\"0\" file=\"" + xml_escape(name) + "\"/>\n";
  }
  xml += "  </Collection>\n</VTKFile>\n";
  write_file_atomically(file_, xml);
}

// ---------------------------------------------------------------------------

namespace {

template <class Vec3s>  // std::vector<Vec3> or Vec3Array
vtkNew<vtkDoubleArray> vector_array(const char* name, const Vec3s& v) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(3);
  a->SetNumberOfTuples(static_cast<vtkIdType>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a->SetTypedTuple(static_cast<vtkIdType>(i), v[i].data());
  return a;
}

template <class VtkArray, class T>
vtkNew<VtkArray> scalar_array(const char* name, const std::vector<T>& v) {
  vtkNew<VtkArray> a;
  a->SetName(name);
  a->SetNumberOfTuples(static_cast<vtkIdType>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a->SetValue(static_cast<vtkIdType>(i), v[i]);
  return a;
}

void write_polydata(vtkPolyData* pd, const fs::path& path, const std::string& what) {
  // VTK opens exactly the name it is given (no extension added or required), so
  // the frame is written as NAME_000001.vtp.tmp and renamed once complete.
  const fs::path tmp = tmp_name(path);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(pd);
  writer->SetDataModeToBinary();  // never appended mode: ParaView 5.11 + new expat reads 0 points
  writer->SetCompressorTypeToLZ4();  // faster than the default zlib for a few more bytes (docs/benchmarks.md)
  // Write() alone is not enough: VTK 9.2's vtkXMLWriter::Write() returns 1 even when
  // writing failed (e.g. ENOSPC); the failure only shows in the error code.
  const int ok = writer->Write();
  if (ok != 1 || writer->GetErrorCode() != vtkErrorCode::NoError) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error("cannot write " + what + " " + path.string() + ": " + describe_vtk_error(writer->GetErrorCode()));
  }
  rename_into_place(tmp, path);
}

std::string frame_file(const std::string& name, std::size_t frame) {
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, "_%06zu.vtp", frame);
  return name + suffix;
}

std::string piece_file(const std::string& name, std::size_t frame, int rank) {
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, "_%06zu_r%d.vtp", frame, rank);
  return name + suffix;
}

/// A distributed frame as one dataset (NAME_000001.pvtp): the arrays every piece has (name, VTK
/// type, components; of the points or the cells) and the pieces, one a rank. Returns its name.
using ArrayList = std::vector<std::tuple<std::string, std::string, int>>;
std::string write_pieces_summary(const fs::path& dir, const std::string& name, std::size_t frame, int ranks,
                                 const ArrayList& arrays, bool cell_data) {
  const std::string data = cell_data ? "PCellData" : "PPointData";
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PPolyData GhostLevel=\"0\">\n    <" + data + ">\n";
  for (const auto& [array, type, components] : arrays)
    xml += "      <PDataArray type=\"" + type + "\" Name=\"" + array + "\" NumberOfComponents=\"" +
           std::to_string(components) + "\"/>\n";
  xml += "    </" + data + ">\n    <PPoints>\n"
         "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n    </PPoints>\n";
  for (int q = 0; q < ranks; ++q) xml += "    <Piece Source=\"" + xml_escape(piece_file(name, frame, q)) + "\"/>\n";
  xml += "  </PPolyData>\n</VTKFile>\n";
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, "_%06zu.pvtp", frame);
  const std::string summary = name + suffix;
  write_file_atomically(dir / summary, xml);
  return summary;
}

void make_output_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create output directory " + dir.string() + ": " + ec.message());
}

}  // namespace

ParticleSeriesWriter::ParticleSeriesWriter(fs::path dir, std::string name, ParticleFields fields)
    : dir_(std::move(dir)), name_(std::move(name)), fields_(fields), index_(dir_ / (name_ + ".pvd")) {
  make_output_dir(dir_);
}

fs::path ParticleSeriesWriter::write(const ParticleStore& p, double time, const std::vector<int>* intact_bonds) {
  const std::size_t n = p.size();
  if (p.position.size() != n || p.id.size() != n || (fields_.velocity && p.velocity.size() != n) ||
      (fields_.angular_velocity && p.angular_velocity.size() != n) || (fields_.force && p.force.size() != n) ||
      (fields_.material && p.material.size() != n))
    throw Error("ParticleSeriesWriter: particle arrays have inconsistent sizes");

  const std::size_t frame = frames();
  const std::string file = ranks_ > 1 ? piece_file(name_, frame, rank_) : frame_file(name_, frame);
  const fs::path path = dir_ / file;

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();  // keep full precision in the file
  points->SetNumberOfPoints(static_cast<vtkIdType>(n));
  vtkNew<vtkCellArray> verts;  // one vertex cell per particle, or ParaView shows nothing
  verts->AllocateExact(static_cast<vtkIdType>(n), static_cast<vtkIdType>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<vtkIdType>(i);
    points->SetPoint(k, p.position[i].data());
    verts->InsertNextCell(1, &k);
  }

  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetVerts(verts);
  vtkPointData* pdata = pd->GetPointData();
  pdata->AddArray(scalar_array<vtkTypeInt64Array>("id", p.id));
  pdata->AddArray(scalar_array<vtkDoubleArray>("radius", p.radius));
  if (fields_.velocity) pdata->AddArray(vector_array("velocity", p.velocity));
  if (fields_.angular_velocity) pdata->AddArray(vector_array("angular_velocity", p.angular_velocity));
  if (fields_.force) pdata->AddArray(vector_array("force", p.force));
  if (fields_.material) pdata->AddArray(scalar_array<vtkTypeInt32Array>("material", p.material));
  if (intact_bonds) {
    if (intact_bonds->size() != n) throw Error("ParticleSeriesWriter: bond counts do not match the particles");
    pdata->AddArray(scalar_array<vtkTypeInt32Array>("intact_bonds", *intact_bonds));
  }

  write_polydata(pd, path, "particle frame");
  if (ranks_ > 1) {
    ++pieces_written_;
    if (rank_ != 0) return path;
    ArrayList arrays{{"id", "Int64", 1}, {"radius", "Float64", 1}};
    if (fields_.velocity) arrays.emplace_back("velocity", "Float64", 3);
    if (fields_.angular_velocity) arrays.emplace_back("angular_velocity", "Float64", 3);
    if (fields_.force) arrays.emplace_back("force", "Float64", 3);
    if (fields_.material) arrays.emplace_back("material", "Int32", 1);
    if (intact_bonds) arrays.emplace_back("intact_bonds", "Int32", 1);
    const std::string summary = write_pieces_summary(dir_, name_, frame, ranks_, arrays, /*cell_data=*/false);
    index_.add(time, summary);
    return dir_ / summary;
  }
  index_.add(time, file);
  return path;
}

void ParticleSeriesWriter::set_piece(int rank, int ranks, std::size_t frames_written) {
  rank_ = rank;
  ranks_ = ranks;
  pieces_written_ = frames_written;
}

// ---------------------------------------------------------------------------

BondSeriesWriter::BondSeriesWriter(fs::path dir, std::string name)
    : dir_(std::move(dir)), name_(std::move(name)), index_(dir_ / (name_ + ".pvd")) {
  make_output_dir(dir_);
}

fs::path BondSeriesWriter::write(const ParticleStore& p, const BondStore& bonds, double time,
                                 const PeriodicBox& periodic) {
  const std::size_t nb = bonds.size();
  const std::size_t frame = frames();
  const std::string file = ranks_ > 1 ? piece_file(name_, frame, rank_) : frame_file(name_, frame);
  const fs::path path = dir_ / file;
  // Each bond is a line between its particles' centres, with its own two points,
  // so broken bonds stay where they broke in the picture as the particles move on.
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(2 * nb));
  vtkNew<vtkCellArray> lines;
  lines->AllocateExact(static_cast<vtkIdType>(nb), static_cast<vtkIdType>(2 * nb));
  std::vector<double> shear(nb), bend(nb);
  std::vector<int> broken(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const vtkIdType ends[2] = {static_cast<vtkIdType>(2 * b), static_cast<vtkIdType>(2 * b + 1)};
    const Vec3& xi = p.position[static_cast<std::size_t>(bonds.first[b])];
    const Vec3& xj = p.position[static_cast<std::size_t>(bonds.second[b])];
    points->SetPoint(ends[0], xi.data());
    if (periodic.any()) {
      const Vec3 image = xi + periodic.nearest_image(xj - xi);
      points->SetPoint(ends[1], image.data());
    } else {
      points->SetPoint(ends[1], xj.data());
    }
    lines->InsertNextCell(2, ends);
    shear[b] = bonds.shear_force[b].norm();
    bend[b] = bonds.bend_moment[b].norm();
    broken[b] = bonds.broken[b];
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetLines(lines);
  vtkCellData* cd = pd->GetCellData();
  cd->AddArray(scalar_array<vtkTypeInt32Array>("broken", broken));
  cd->AddArray(scalar_array<vtkDoubleArray>("break_time", bonds.break_time));
  cd->AddArray(scalar_array<vtkDoubleArray>("stress_ratio", bonds.stress_ratio));
  cd->AddArray(scalar_array<vtkDoubleArray>("normal_force", bonds.normal_force));
  cd->AddArray(scalar_array<vtkDoubleArray>("shear_force", shear));
  cd->AddArray(scalar_array<vtkDoubleArray>("twist_moment", bonds.twist_moment));
  cd->AddArray(scalar_array<vtkDoubleArray>("bend_moment", bend));
  cd->AddArray(scalar_array<vtkDoubleArray>("radius", bonds.radius));
  write_polydata(pd, path, "bond frame");
  if (ranks_ > 1) {
    ++pieces_written_;
    if (rank_ != 0) return path;
    const ArrayList arrays{{"broken", "Int32", 1},         {"break_time", "Float64", 1}, {"stress_ratio", "Float64", 1},
                           {"normal_force", "Float64", 1}, {"shear_force", "Float64", 1}, {"twist_moment", "Float64", 1},
                           {"bend_moment", "Float64", 1},  {"radius", "Float64", 1}};
    const std::string summary = write_pieces_summary(dir_, name_, frame, ranks_, arrays, /*cell_data=*/true);
    index_.add(time, summary);
    return dir_ / summary;
  }
  index_.add(time, file);
  return path;
}

void BondSeriesWriter::set_piece(int rank, int ranks, std::size_t frames_written) {
  rank_ = rank;
  ranks_ = ranks;
  pieces_written_ = frames_written;
}

// ---------------------------------------------------------------------------

std::string ToolSeriesWriter::series_name(const std::string& tool_name) {
  std::string name = "tool_" + tool_name;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return name;
}

ToolSeriesWriter::ToolSeriesWriter(fs::path dir, const std::string& tool_name)
    : dir_(std::move(dir)), name_(series_name(tool_name)), index_(dir_ / (name_ + ".pvd")) {
  make_output_dir(dir_);
}

fs::path ToolSeriesWriter::write(Tool& tool, double time) {
  const TriangleMesh& mesh = tool.mesh;
  const std::string file = frame_file(name_, index_.size());
  const fs::path path = dir_ / file;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.vertices().size()));
  for (std::size_t v = 0; v < mesh.vertices().size(); ++v)
    points->SetPoint(static_cast<vtkIdType>(v), tool.to_world(mesh.vertices()[v]).data());
  vtkNew<vtkCellArray> polys;
  polys->AllocateExact(static_cast<vtkIdType>(mesh.triangle_count()), static_cast<vtkIdType>(3 * mesh.triangle_count()));
  for (const auto& t : mesh.triangles()) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  std::vector<Vec3> force = tool.mean_triangle_forces();
  force.resize(mesh.triangle_count(), Vec3::Zero());  // not tracked yet: zeros
  const Eigen::Matrix3d rotation = tool.orientation.toRotationMatrix();
  std::vector<double> pressure(mesh.triangle_count());
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    pressure[t] = std::abs(force[t].dot(rotation * mesh.normal(t))) / mesh.area(t);
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetPolys(polys);
  vtkCellData* cd = pd->GetCellData();
  cd->AddArray(vector_array("force", force));
  cd->AddArray(scalar_array<vtkDoubleArray>("pressure", pressure));
  write_polydata(pd, path, "tool frame");
  index_.add(time, file);
  tool.reset_triangle_forces();
  return path;
}

// ---------------------------------------------------------------------------

namespace {

/// A unit vector perpendicular to unit n: `preferred` made perpendicular, or the coordinate axis
/// least along n where `preferred` is (nearly) along n.
Vec3 perpendicular_to(const Vec3& n, const Vec3& preferred) {
  Vec3 u = preferred - preferred.dot(n) * n;
  if (u.norm() < 1e-6) {
    const Vec3 a = n.cwiseAbs();
    const Vec3 axis = a.x() <= a.y() && a.x() <= a.z() ? Vec3::UnitX() : a.y() <= a.z() ? Vec3::UnitY() : Vec3::UnitZ();
    u = axis - axis.dot(n) * n;
  }
  return u.normalized();
}

/// The extremes of the box's 8 corners along the unit direction d, measured from `origin`.
std::pair<double, double> box_span(const Vec3& lo, const Vec3& hi, const Vec3& origin, const Vec3& d) {
  double a = std::numeric_limits<double>::infinity(), b = -a;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(), c & 4 ? hi.z() : lo.z());
    const double s = (corner - origin).dot(d);
    a = std::min(a, s);
    b = std::max(b, s);
  }
  return {a, b};
}

/// Appends a wall's surface: its points to `points`, its facets to `polys`; returns the facets.
vtkIdType add_wall_surface(const Wall& wall, const Vec3& lo, const Vec3& hi, vtkPoints* points, vtkCellArray* polys) {
  const auto point = [&](const Vec3& x) { return points->InsertNextPoint(x.data()); };
  if (wall.kind == Wall::Kind::plane) {
    const PlaneWall& w = wall.plane;
    const Vec3 n = w.normal.normalized(), u = perpendicular_to(n, w.axis_u), v = n.cross(u);
    auto [u0, u1] = box_span(lo, hi, w.point, u);
    auto [v0, v1] = box_span(lo, hi, w.point, v);
    if (w.half_u > 0.0) {  // a finite rectangle: its own size
      u0 = -w.half_u, u1 = w.half_u, v0 = -w.half_v, v1 = w.half_v;
    }
    const vtkIdType ids[4] = {point(w.point + u0 * u + v0 * v), point(w.point + u1 * u + v0 * v),
                              point(w.point + u1 * u + v1 * v), point(w.point + u0 * u + v1 * v)};
    polys->InsertNextCell(4, ids);
    return 1;
  }
  const CylinderWall& c = wall.cylinder;
  const Vec3 a = c.axis.normalized(), e1 = perpendicular_to(a, Vec3::UnitX()), e2 = a.cross(e1);
  auto [h0, h1] = box_span(lo, hi, c.point, a);
  if (c.half_height > 0.0) h0 = -c.half_height, h1 = c.half_height;
  constexpr int facets = 64;
  const vtkIdType first = points->GetNumberOfPoints();
  for (int k = 0; k < facets; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / facets;
    const Vec3 r = c.radius * (std::cos(phi) * e1 + std::sin(phi) * e2);
    point(c.point + h0 * a + r);
    point(c.point + h1 * a + r);
  }
  for (int k = 0; k < facets; ++k) {
    const vtkIdType b = first + 2 * k, next = first + 2 * ((k + 1) % facets);
    const vtkIdType ids[4] = {b, next, next + 1, b + 1};
    polys->InsertNextCell(4, ids);
  }
  return facets;
}

}  // namespace

WallSeriesWriter::WallSeriesWriter(fs::path dir) : dir_(std::move(dir)), index_(dir_ / "walls.pvd") {
  make_output_dir(dir_);
}

fs::path WallSeriesWriter::write(const std::vector<Wall>& walls, const Vec3& extent_min, const Vec3& extent_max,
                                 double time) {
  const std::string file = frame_file("walls", index_.size());
  const fs::path path = dir_ / file;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  vtkNew<vtkCellArray> polys;
  std::vector<std::int32_t> wall_of_cell;
  std::vector<Vec3> force;
  vtkNew<vtkStringArray> names;
  names->SetName("wall_names");
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const vtkIdType cells = add_wall_surface(walls[w], extent_min, extent_max, points, polys);
    wall_of_cell.insert(wall_of_cell.end(), static_cast<std::size_t>(cells), static_cast<std::int32_t>(w));
    force.insert(force.end(), static_cast<std::size_t>(cells), walls[w].force);
    names->InsertNextValue(walls[w].name.empty() ? "wall " + std::to_string(w) : walls[w].name);
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetPolys(polys);
  vtkCellData* cd = pd->GetCellData();
  cd->AddArray(scalar_array<vtkTypeInt32Array>("wall", wall_of_cell));
  cd->AddArray(vector_array("force", force));
  pd->GetFieldData()->AddArray(names);
  write_polydata(pd, path, "walls frame");
  index_.add(time, file);
  return path;
}

// ---------------------------------------------------------------------------

CsvTable::CsvTable(fs::path file, std::vector<std::string> columns)
    : file_(std::move(file)), columns_(std::move(columns)), dirty_(true) {
  if (columns_.empty()) throw Error("CSV table " + file_.string() + " has no columns");
  for (const auto& c : columns_)  // no quoting: names must be plain
    if (c.find_first_of(",\"\n\r") != std::string::npos)
      throw Error("CSV column name '" + c + "' in " + file_.string() + " contains a comma, quote or newline");
}

CsvTable::~CsvTable() {
  if (!dirty_) return;
  try {
    flush();
  } catch (const std::exception& e) {
    std::cerr << "firn: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "firn: cannot write " << file_.string() << '\n';
  }
}

void CsvTable::append(const std::vector<double>& row) {
  if (row.size() != columns_.size())
    throw Error("CSV table " + file_.string() + ": row has " + std::to_string(row.size()) + " values, expected " +
                std::to_string(columns_.size()));
  rows_.push_back(row);
  dirty_ = true;
}

void CsvTable::flush() {
  std::string text;
  auto add_rows = [&](std::size_t from) {
    for (std::size_t i = from; i < rows_.size(); ++i) {
      const auto& row = rows_[i];
      for (std::size_t j = 0; j < row.size(); ++j) {
        if (j) text += ',';
        append_number(text, row[j]);
      }
      text += '\n';
    }
  };
  if (rewrite_) {
    for (std::size_t j = 0; j < columns_.size(); ++j) text += (j ? "," : "") + columns_[j];
    text += '\n';
    add_rows(0);
    write_file_atomically(file_, text);
    rewrite_ = false;
  } else if (written_ < rows_.size()) {
    add_rows(written_);
    std::FILE* f = std::fopen(file_.c_str(), "ab");
    if (!f) throw Error("cannot write " + file_.string() + ": " + std::strerror(errno));
    const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    int err = written ? 0 : errno;
    if (std::fclose(f) != 0 && err == 0) err = errno;
    if (!written || err != 0) {
      rewrite_ = true;  // a part of the rows may be in: the next flush writes the file whole
      throw Error("cannot write " + file_.string() + ": " + std::strerror(err != 0 ? err : EIO));
    }
  }
  written_ = rows_.size();
  dirty_ = false;
}

}  // namespace firn::io
