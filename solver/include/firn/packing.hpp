#pragma once
// Snow packings of monodisperse ice spheres (the paper's Methods, "Particle packing
// and microstructure approximation"): ballistic deposition gives a random dense
// packing; random particles are then removed, never one whose removal would
// disconnect the packing, until the target snow density is reached. Pairs closer
// than the bonding distance (1.1 diameters) form the connectivity graph, and later
// the bonds. Also: reading a packing someone else made (micro-tomography, ...).
#include <firn/domain.hpp>
#include <firn/mesh.hpp>
#include <firn/sizes.hpp>
#include <firn/types.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace firn {

/// Where spheres are packed: every sphere lies wholly inside it.
struct PackingRegion {
  enum class Kind { box, cylinder, mesh };
  Kind kind = Kind::box;
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  ///< box: lower and upper corners; mesh: its bounds
  Vec3 base = Vec3::Zero();                     ///< cylinder: centre of the bottom face; axis along +z
  double radius = 0.0, height = 0.0;            ///< cylinder
  std::shared_ptr<const TriangleMesh> surface;  ///< mesh: a closed surface in world coordinates, indexed
  double enclosed_volume = 0.0;                 ///< mesh: the volume it encloses, m^3

  static PackingRegion box(const Vec3& min, const Vec3& max);
  static PackingRegion cylinder(const Vec3& base, double radius, double height);
  /// The inside of a closed (watertight) triangle mesh: every edge borders exactly two
  /// triangles. Throws Error naming `what` and the open edges otherwise.
  static PackingRegion closed_mesh(TriangleMesh mesh, const std::string& what = "mesh");

  double volume() const;
  double bottom() const;  ///< lowest z
  double top() const;     ///< highest z
  /// Whether a sphere of radius `r` centred at `x` lies inside, up to `tolerance` (m).
  bool contains_sphere(const Vec3& x, double r, double tolerance = 0.0) const;
  /// Throws Error for non-finite or non-positive sizes.
  void validate() const;
  /// "box [0, 0, 0] to [1, 1, 1] m", "cylinder base [0, 0, 0] m, radius 1 m, height 2 m".
  std::string describe() const;
};

/// How the spheres are packed before removal: `deposition` (drop and roll, solid fraction
/// about 0.58 in the bulk) or `settling` (a gas settled under its weight, about 0.62-0.64).
enum class PackingMethod { deposition, settling };

struct PackingRequest {
  PackingRegion region;
  PackingMethod method = PackingMethod::deposition;
  double diameter = 0.0;           ///< sphere diameter, m (one size)
  /// Several sizes (kind not single: used instead of `diameter`), by settling only: drawn for the
  /// settled gas, then removed at random as one size is (so the sizes keep their distribution).
  SizeDistribution sizes;
  double target_density = 0.0;     ///< snow density: particles' mass / region volume, kg/m^3
  double particle_density = 917;   ///< ice, kg/m^3
  /// Connectivity distance in diameters (>= 1); for several sizes a multiple of each pair's
  /// Ri + Rj, as sim:bond's distance.
  double bond_distance = 1.1;
  std::uint64_t seed = 1;
  /// Periodic axes (x and y only, a box region spanning each period from its origin): packed with
  /// no walls across them, the spheres meeting across the faces; only by settling.
  PeriodicBox periodic;
};

struct PackingResult {
  std::vector<Vec3> centres;           ///< in deposition order (roughly bottom to top)
  std::vector<double> radii;           ///< of each sphere, m
  double radius = 0.0;                 ///< of every sphere, m (several sizes: the largest)
  double achieved_density = 0.0;       ///< kg/m^3, within 1% of the target
  double solid_fraction = 0.0;         ///< sphere volume / region volume
  double coordination_number = 0.0;    ///< mean number of neighbours closer than bond_distance diameters
  double deposited_density = 0.0;      ///< kg/m^3 of the deposited (or settled) packing, before removal
  double deposited_solid_fraction = 0.0;
  std::size_t deposited = 0;           ///< spheres the deposition (or settling) left inside the region
  std::size_t removed = 0;             ///< of those, removed to reach the target
};

/// The generalised winding number of a closed mesh at p: about 1 inside, 0 outside
/// (Jacobson et al. 2013; the sum of the triangles' solid angles over 4 pi, whatever
/// the winding's orientation).
double winding_number(const TriangleMesh& mesh, const Vec3& p);

/// Ballistic deposition ("drop and roll", Visscher & Bolsterli 1972): spheres fall
/// one at a time at a random horizontal position, roll down over the spheres and
/// walls below them (steepest descent, geometric, frictionless) until they rest on
/// the floor or on three supports, until the region is full to its top. Returns the
/// centres of the spheres wholly inside the region, in deposition order. Walls are
/// the region's sides (a cylinder's wall is a polygon inscribed within 1e-3
/// diameters of it). A mesh region is filled as its bounding box and cut to the spheres
/// wholly inside the surface, keeping the largest group of touching spheres (a cookie
/// cutter: near the surface the packing is cut, not packed against it).
/// Deterministic for a seed. Throws Error for a region too small
/// for one sphere or non-positive sizes.
std::vector<Vec3> deposit_spheres(const PackingRegion& region, double diameter, std::uint64_t seed);

/// Settling: a loose random gas of frictionless spheres sinks under its weight into the
/// region's box or cylinder (open at the top), and the weight plus overlap energy is
/// minimised (FIRE) while the weight is lowered in stages, to a jammed random close
/// packing (solid fraction about 0.63 in the bulk; the paper's ballistic deposition
/// reached 0.62, 570 kg/m3), cut at the region's top. The spheres do not overlap: they
/// are minimised 0.2 % larger. A mesh region is settled as its bounding box and cut as
/// deposit_spheres does. Deterministic for a seed. Throws Error as deposit_spheres does.
std::vector<Vec3> settle_spheres(const PackingRegion& region, double diameter, std::uint64_t seed,
                                 const PeriodicBox& periodic = {});

/// Deposition (or settling), then seeded random removal that keeps the graph of pairs closer than
/// bond_distance x diameter connected (it never removes an articulation point), until
/// the density is within 1% of the target. Deterministic for a seed (bit-identical
/// centres on a given build; no threads). Throws Error naming the limit when the
/// target is out of reach: above what the deposition or settling reached in the region (walls
/// lower it: a 24 d cube reaches about 505 kg/m3, the bulk about 535), below one
/// particle in the region, or between two particle counts neither within 1%.
/// Connectivity itself never stops the removal: a connected graph of two or more
/// particles always has two whose removal keeps it connected.
PackingResult generate_packing(const PackingRequest& request);

/// Pairs (i, j), i < j, whose centres are closer than `distance` (up to a relative
/// 1e-9, so that spheres touching at exactly `distance` count), in increasing order. On
/// `periodic`'s axes (each at least 3 x distance long, centres inside the box) between nearest images.
std::vector<std::pair<Index, Index>> pairs_within(const std::vector<Vec3>& centres, double distance,
                                                  const PeriodicBox& periodic = {});

/// Pairs (i, j), i < j, whose centres are closer than factor x (Ri + Rj) (up to a relative 1e-9),
/// in increasing order; as pairs_within for spheres of several sizes.
std::vector<std::pair<Index, Index>> pairs_closer_than(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                                                       double factor, const PeriodicBox& periodic = {});

/// Pairs (i, j), i < j, whose centres are closer than factor x (Ri + Rj) + extra (up to a relative
/// 1e-9), in increasing order. For several sizes the cells are the smallest pair's reach and each
/// sphere looks for its partners no larger than itself, so the cost per sphere does not grow with
/// the size ratio as one grid of the largest reach would.
std::vector<std::pair<Index, Index>> pairs_reaching(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                                                    double factor, double extra, const PeriodicBox& periodic = {});

/// A packing read from a file.
struct PackingFile {
  std::vector<Vec3> centres;
  std::vector<double> radii;
};

/// Reads a CSV packing: a header line naming the columns x, y, z and radius (any
/// order; other columns are ignored), then one sphere per line, in metres. Blank
/// lines and lines starting with '#' are skipped. Throws Error naming the file and
/// the line for anything else.
PackingFile read_packing_csv(const std::filesystem::path& path);

}  // namespace firn
