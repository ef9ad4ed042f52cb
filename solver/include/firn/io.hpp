#pragma once
// Output the solver owns: VTK XML series for ParaView (written with the VTK
// library, binary data mode: see docs/output.md) and CSV tables. Every file is
// written under a temporary name and renamed, so a crash never leaves half a file.
#include <firn/bond.hpp>
#include <firn/particles.hpp>
#include <firn/tool.hpp>
#include <firn/wall.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace firn::io {

/// Writes `content` to `path.tmp`, flushes, then renames onto `path`.
/// Throws firn::Error naming the file on failure (unwritable dir, full disk).
void write_file_atomically(const std::filesystem::path& path, const std::string& content);

/// The .pvd index of one time series (ParaView opens the whole series from it).
class PvdIndex {
 public:
  explicit PvdIndex(std::filesystem::path pvd_file);
  /// Adds a frame (file name relative to the .pvd's folder) and rewrites the index atomically.
  void add(double time, const std::string& file);
  std::size_t size() const { return frames_.size(); }
  using Frames = std::vector<std::pair<double, std::string>>;  ///< (time, file) per frame
  const Frames& frames() const { return frames_; }
  /// Replaces the frames (a run resumed from a checkpoint) and rewrites the index.
  void replace(Frames frames);

 private:
  void write() const;
  std::filesystem::path file_;
  Frames frames_;
};

/// Which optional per-particle arrays to write (id and radius are always written).
struct ParticleFields {
  bool velocity = true;
  bool angular_velocity = true;
  bool force = true;
  bool material = true;
};

/// Writes DIR/NAME_000000.vtp, DIR/NAME_000001.vtp, ... and DIR/NAME.pvd.
class ParticleSeriesWriter {
 public:
  ParticleSeriesWriter(std::filesystem::path dir, std::string name = "particles",
                       ParticleFields fields = {});
  /// Writes one frame at simulated time `time`; returns the frame's path.
  /// With `intact_bonds` (one count per particle) an "intact_bonds" array is added.
  std::filesystem::path write(const ParticleStore& particles, double time,
                              const std::vector<int>* intact_bonds = nullptr);
  std::size_t frames() const { return ranks_ > 1 ? pieces_written_ : index_.size(); }
  PvdIndex& index() { return index_; }
  const std::filesystem::path& dir() const { return dir_; }
  /// A distributed run: each rank writes its own particles as NAME_000001_rK.vtp, and rank 0
  /// also NAME_000001.pvtp, which gathers the pieces into one dataset, and the .pvd of those.
  /// `frames_written`: a resumed run's frames so far.
  void set_piece(int rank, int ranks, std::size_t frames_written = 0);

 private:
  std::filesystem::path dir_;
  std::string name_;
  ParticleFields fields_;
  PvdIndex index_;
  int rank_ = 0, ranks_ = 1;
  std::size_t pieces_written_ = 0;
};

/// Writes bonds as lines, DIR/NAME_000000.vtp, ... and DIR/NAME.pvd, with cell arrays
/// broken (0/1), break_time, stress_ratio, normal_force, shear_force, twist_moment,
/// bend_moment and radius. Broken bonds are kept, so ParaView shows where snow failed. In a
/// periodic domain a bond across a periodic face is drawn from its first particle to the nearest
/// image of its second: it sticks out of the box by at most its length, instead of crossing it.
class BondSeriesWriter {
 public:
  BondSeriesWriter(std::filesystem::path dir, std::string name = "bonds");
  std::filesystem::path write(const ParticleStore& particles, const BondStore& bonds, double time,
                              const PeriodicBox& periodic = {});
  std::size_t frames() const { return ranks_ > 1 ? pieces_written_ : index_.size(); }
  PvdIndex& index() { return index_; }
  /// A distributed run: as ParticleSeriesWriter::set_piece (each rank the bonds it writes).
  void set_piece(int rank, int ranks, std::size_t frames_written = 0);

 private:
  std::filesystem::path dir_;
  std::string name_;
  PvdIndex index_;
  int rank_ = 0, ranks_ = 1;
  std::size_t pieces_written_ = 0;
};

/// Writes the walls as surfaces in their place at each frame, DIR/walls_000000.vtp, ... and
/// DIR/walls.pvd: a finite plane as its rectangle, an infinite one as the rectangle of the plane
/// that covers `extent` (the particles' box, so a floor lies under what it carries), a cylinder as
/// its mantle in 64 facets, as long as the wall or, infinite, as `extent` along its axis. Cell
/// arrays: wall (the wall's index in the simulation) and force (the particles' force on the
/// whole wall, N); a field array names the walls.
class WallSeriesWriter {
 public:
  explicit WallSeriesWriter(std::filesystem::path dir);
  std::filesystem::path write(const std::vector<Wall>& walls, const Vec3& extent_min, const Vec3& extent_max,
                              double time);
  std::size_t frames() const { return index_.size(); }
  PvdIndex& index() { return index_; }

 private:
  std::filesystem::path dir_;
  PvdIndex index_;
};

/// Writes a tool as a surface in its place at each frame, DIR/tool_NAME_000000.vtp, ...
/// and DIR/tool_NAME.pvd, with cell arrays force (the mean force the particles put on
/// each triangle since the last frame, N) and pressure (its normal part per area, Pa).
class ToolSeriesWriter {
 public:
  ToolSeriesWriter(std::filesystem::path dir, const std::string& tool_name);
  /// Writes a frame and resets the tool's per-triangle sums for the next one.
  std::filesystem::path write(Tool& tool, double time);
  std::size_t frames() const { return index_.size(); }
  PvdIndex& index() { return index_; }
  /// "tool_" + the name with anything but letters, digits, '-' and '_' made '_'.
  static std::string series_name(const std::string& tool_name);

 private:
  std::filesystem::path dir_;
  std::string name_;
  PvdIndex index_;
};

/// A CSV table with a header row. Numbers are written in the shortest form that reads back
/// as the same double. The first flush() writes the file atomically (header and rows so far,
/// replacing any file of that name); later ones append the rows added since (one write each),
/// so a long record costs each row once. Rows are also kept (checkpoints save them).
class CsvTable {
 public:
  CsvTable(std::filesystem::path file, std::vector<std::string> columns);
  ~CsvTable();
  CsvTable(const CsvTable&) = delete;  // a copy would rewrite the same file from its destructor
  CsvTable& operator=(const CsvTable&) = delete;
  void append(const std::vector<double>& row);  ///< throws if the width differs
  void flush();
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return rows_.size(); }
  const std::vector<std::vector<double>>& data() const { return rows_; }

 private:
  std::filesystem::path file_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
  bool dirty_ = false;
  bool rewrite_ = true;       ///< the next flush writes the whole file (first one, or after a failed append)
  std::size_t written_ = 0;   ///< rows in the file
};

}  // namespace firn::io
