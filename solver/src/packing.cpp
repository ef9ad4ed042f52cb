// Packing generator: ballistic deposition (drop and roll), connectivity-preserving
// random removal, and the CSV reader. Everything is sequential and uses only the
// seeded engine below, so a seed gives bit-identical centres on a given build.
#include <firn/packing.hpp>

#include "seeded_random.hpp"
#include "settling.hpp"

#include <functional>
#include <numeric>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace firn {

// ------------------------------------------------------------------ regions

namespace {

std::string number_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}

std::string density_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", x);
  return buffer;
}

std::string vec_text(const Vec3& v) {
  std::string text(1, '[');  // appending, not "[" + ...: GCC 12 warns falsely (-Wrestrict) on that
  text += number_text(v.x());
  text += ", ";
  text += number_text(v.y());
  text += ", ";
  text += number_text(v.z());
  text += ']';
  return text;
}

}  // namespace

PackingRegion PackingRegion::box(const Vec3& min, const Vec3& max) {
  PackingRegion r;
  r.kind = Kind::box;
  r.min = min;
  r.max = max;
  return r;
}

PackingRegion PackingRegion::cylinder(const Vec3& base, double radius, double height) {
  PackingRegion r;
  r.kind = Kind::cylinder;
  r.base = base;
  r.radius = radius;
  r.height = height;
  return r;
}

PackingRegion PackingRegion::closed_mesh(TriangleMesh mesh, const std::string& what) {
  std::size_t open = 0;
  for (std::size_t e = 0; e < mesh.edge_count(); ++e)
    if (mesh.edge_triangles(static_cast<Index>(e)).size() != 2) ++open;
  if (open > 0)
    throw Error("region " + what + ": the mesh is not closed: " + std::to_string(open) + " of its " +
                std::to_string(mesh.edge_count()) +
                " edges do not border exactly two triangles (a packing region must be a watertight surface)");
  double six_volume = 0.0;  // divergence theorem: the sum of the tetrahedra to the origin
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    six_volume += mesh.corner(t, 0).dot(mesh.corner(t, 1).cross(mesh.corner(t, 2)));
  PackingRegion r;
  r.kind = Kind::mesh;
  r.min = mesh.lower();
  r.max = mesh.upper();
  r.enclosed_volume = std::abs(six_volume) / 6.0;
  // Cells about the mean triangle's size: a sphere query visits few of them.
  const double cell = std::cbrt((r.max - r.min).prod() / static_cast<double>(mesh.triangle_count()));
  mesh.build_index(cell > 0 ? cell : (r.max - r.min).norm());
  r.surface = std::make_shared<const TriangleMesh>(std::move(mesh));
  return r;
}

double winding_number(const TriangleMesh& mesh, const Vec3& p) {
  double solid_angle = 0.0;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    // Van Oosterom and Strackee (1983): tan(omega / 2) of the triangle seen from p.
    const Vec3 a = mesh.corner(t, 0) - p, b = mesh.corner(t, 1) - p, c = mesh.corner(t, 2) - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    solid_angle += 2.0 * std::atan2(numerator, denominator);
  }
  return std::abs(solid_angle) / (4.0 * pi);
}

double PackingRegion::volume() const {
  if (kind == Kind::box) return (max - min).prod();
  if (kind == Kind::mesh) return enclosed_volume;
  return pi * radius * radius * height;
}

double PackingRegion::bottom() const { return kind == Kind::cylinder ? base.z() : min.z(); }
double PackingRegion::top() const { return kind == Kind::cylinder ? base.z() + height : max.z(); }

bool PackingRegion::contains_sphere(const Vec3& x, double r, double tolerance) const {
  if (kind == Kind::mesh) {
    const double reach = r - tolerance;
    if (reach > 0) {
      thread_local std::vector<Index> near;
      near.clear();
      surface->triangles_near(x, reach, near);
      for (Index t : near) {
        const auto k = static_cast<std::size_t>(t);
        if (closest_point_on_triangle(x, surface->corner(k, 0), surface->corner(k, 1), surface->corner(k, 2))
                .distance2 < reach * reach)
          return false;
      }
    }
    return winding_number(*surface, x) > 0.5;
  }
  if (kind == Kind::box)
    return ((x.array() - r + tolerance) >= min.array()).all() && ((x.array() + r - tolerance) <= max.array()).all();
  const double rho = std::hypot(x.x() - base.x(), x.y() - base.y());
  return rho + r <= radius + tolerance && x.z() - r + tolerance >= base.z() &&
         x.z() + r - tolerance <= base.z() + height;
}

void PackingRegion::validate() const {
  if (kind == Kind::mesh) {
    if (!surface) throw Error("region: a mesh region needs its surface (PackingRegion::closed_mesh)");
    if (!(enclosed_volume > 0)) throw Error("region: the mesh encloses no volume");
    return;
  }
  if (kind == Kind::box) {
    if (!min.allFinite() || !max.allFinite()) throw Error("region: box corners must be finite");
    if (!((max.array() > min.array()).all()))
      throw Error("region: box max " + vec_text(max) + " must be greater than min " + vec_text(min) +
                  " in every coordinate");
    return;
  }
  if (!base.allFinite()) throw Error("region: cylinder base must be finite");
  if (!(radius > 0) || !std::isfinite(radius))
    throw Error("region: cylinder radius must be > 0, got " + number_text(radius) + " m");
  if (!(height > 0) || !std::isfinite(height))
    throw Error("region: cylinder height must be > 0, got " + number_text(height) + " m");
}

std::string PackingRegion::describe() const {
  if (kind == Kind::box) return "box " + vec_text(min) + " to " + vec_text(max) + " m";
  if (kind == Kind::mesh)
    return "closed mesh of " + std::to_string(surface ? surface->triangle_count() : 0) + " triangles within " +
           vec_text(min) + " to " + vec_text(max) + " m, enclosing " + number_text(enclosed_volume) + " m^3";
  return "cylinder base " + vec_text(base) + " m, radius " + number_text(radius) + " m, height " +
         number_text(height) + " m";
}

// ---------------------------------------------------------------- utilities

namespace {

constexpr double two_pi = 2.0 * pi;
constexpr double infinity = std::numeric_limits<double>::infinity();

using detail::Random;

/// First phi in [phi_min, phi_max] where h(phi) = A cos phi + B sin phi + C crosses
/// zero downwards (h' <= 0), or infinity. `immediate`: an h already below zero and
/// falling at phi_min counts as crossing there.
double first_downward_crossing(double A, double B, double C, double phi_min, double phi_max, bool immediate) {
  if (immediate) {
    const double c = std::cos(phi_min), s = std::sin(phi_min);
    if (A * c + B * s + C < 0 && B * c - A * s <= 0) return phi_min;
  }
  const double R = std::hypot(A, B);
  if (!(R > 1e-300)) return infinity;
  const double c = -C / R;
  if (c > 1.0 || c < -1.0) return infinity;
  // h = R cos(phi - alpha) + C falls through zero at phi - alpha = +acos(c).
  double phi = std::atan2(B, A) + std::acos(c);
  const double from = phi_min - 1e-12;
  phi -= two_pi * std::floor((phi - from) / two_pi);
  if (phi > phi_max) return infinity;
  return std::max(phi, phi_min);
}

/// Centres satisfy (x - point) . normal >= 0 (normal of unit length, toward the inside).
struct Plane {
  Vec3 point, normal;
  double gap(const Vec3& x) const { return (x - point).dot(normal); }
};

// ---------------------------------------------------------------- deposition

/// Drop-and-roll deposition into one region. A constraint is a placed sphere
/// (id >= 0: centres at least d apart) or a wall plane (id < 0: planes_[-id - 1]).
class Deposition {
 public:
  Deposition(const PackingRegion& region, double diameter, std::uint64_t seed);
  std::vector<Vec3> run();

 private:
  using Active = std::vector<int>;
  struct Motion {
    bool valid = false, rest = false;
    std::array<int, 3> on{};  ///< constraints kept while moving
    int count = 0;
    Vec3 v = Vec3::Zero();    ///< direction of motion (projected gravity)
  };

  Vec3 drop_point();
  /// Rolls a sphere from `p` to rest; false when the path degenerated (the drop is retried).
  bool roll(Vec3& p);
  Motion descend(const Vec3& p, const Active& active) const;
  Vec3 normal(int id, const Vec3& p) const {
    return id >= 0 ? Vec3((p - x_[static_cast<std::size_t>(id)]).normalized()) : planes_[static_cast<std::size_t>(-id - 1)].normal;
  }
  double gap(int id, const Vec3& p) const {
    return id >= 0 ? (p - x_[static_cast<std::size_t>(id)]).norm() - d_ : planes_[static_cast<std::size_t>(-id - 1)].gap(p);
  }
  bool fits(const Vec3& p) const;
  void insert(const Vec3& p);

  // Cell grid of edge d over the centres' domain; layers are added as the pile grows.
  int cell_x(double x) const { return std::clamp(static_cast<int>(std::floor((x - lo_.x()) / d_)), 0, nx_ - 1); }
  int cell_y(double y) const { return std::clamp(static_cast<int>(std::floor((y - lo_.y()) / d_)), 0, ny_ - 1); }
  int cell_z(double z) const { return std::max(0, static_cast<int>(std::floor((z - lo_.z()) / d_))); }
  template <class F>
  void for_each_near(const Vec3& centre, double reach, F&& f) const;

  static constexpr int slots_per_cell = 8;  // centres >= d apart: at most one per octant of a d-cube

  PackingRegion region_;
  double d_, r_;
  Random random_;
  std::vector<Plane> planes_;  ///< planes_[0] is the floor
  bool cylinder_ = false;
  Vec3 axis_ = Vec3::Zero();  ///< cylinder: a point on the axis
  double drop_radius_ = 0.0;  ///< cylinder: drops within this distance of the axis
  double z_cut_ = 0.0;        ///< highest centre wholly inside the region
  Vec3 lo_;
  int nx_ = 1, ny_ = 1, layers_ = 0;
  std::vector<Index> slots_;
  std::vector<std::uint8_t> count_;
  std::vector<Vec3> x_;
  double z_highest_ = -infinity;
};

Deposition::Deposition(const PackingRegion& region, double diameter, std::uint64_t seed)
    : region_(region), d_(diameter), r_(diameter / 2), random_(seed) {
  const double z0 = region.bottom() + r_;
  z_cut_ = region.top() - r_;
  planes_.push_back({Vec3(0, 0, z0), Vec3::UnitZ()});
  Vec3 domain_lo, domain_hi;
  if (region.kind == PackingRegion::Kind::box) {
    const Vec3 lo = (region.min.array() + r_).matrix(), hi = (region.max.array() - r_).matrix();
    planes_.push_back({lo, Vec3::UnitX()});
    planes_.push_back({hi, -Vec3::UnitX()});
    planes_.push_back({lo, Vec3::UnitY()});
    planes_.push_back({hi, -Vec3::UnitY()});
    domain_lo = lo;
    domain_hi = hi;
  } else {
    cylinder_ = true;
    axis_ = region.base;
    // The wall is a regular polygon inscribed in the circle the centres may reach:
    // enough faces to stay within 1e-3 d of the true cylinder, every face a plane.
    const double reach = region.radius - r_;
    int faces = 16;
    if (reach > 0) {
      const double deficit = std::min(1e-3 * d_ / reach, 1.0);
      faces = std::max(16, static_cast<int>(std::ceil(pi / std::acos(1.0 - deficit))));
    }
    const double inradius = reach * std::cos(pi / faces);
    for (int k = 0; k < faces; ++k) {
      const double angle = two_pi * (k + 0.5) / faces;
      const Vec3 outward(std::cos(angle), std::sin(angle), 0.0);
      planes_.push_back({axis_ + inradius * outward, -outward});
    }
    drop_radius_ = inradius;
    domain_lo = axis_ - Vec3(reach, reach, 0);
    domain_hi = axis_ + Vec3(reach, reach, 0);
  }
  lo_ = Vec3(domain_lo.x(), domain_lo.y(), z0);
  nx_ = std::max(1, static_cast<int>(std::ceil((domain_hi.x() - domain_lo.x()) / d_ + 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil((domain_hi.y() - domain_lo.y()) / d_ + 1e-9)));
}

template <class F>
void Deposition::for_each_near(const Vec3& centre, double reach, F&& f) const {
  const int x0 = cell_x(centre.x() - reach), x1 = cell_x(centre.x() + reach);
  const int y0 = cell_y(centre.y() - reach), y1 = cell_y(centre.y() + reach);
  const int z0 = cell_z(centre.z() - reach), z1 = std::min(cell_z(centre.z() + reach), layers_ - 1);
  for (int iz = z0; iz <= z1; ++iz)
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const std::size_t cell = (static_cast<std::size_t>(iz) * static_cast<std::size_t>(ny_) + static_cast<std::size_t>(iy)) *
                                     static_cast<std::size_t>(nx_) + static_cast<std::size_t>(ix);
        for (int s = 0; s < count_[cell]; ++s) f(slots_[cell * slots_per_cell + static_cast<std::size_t>(s)]);
      }
}

void Deposition::insert(const Vec3& p) {
  const int iz = cell_z(p.z());
  const std::size_t layer = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  if (iz >= layers_) {
    layers_ = iz + 1;
    count_.resize(layer * static_cast<std::size_t>(layers_), 0);
    slots_.resize(count_.size() * slots_per_cell, -1);
  }
  const std::size_t cell = (static_cast<std::size_t>(iz) * static_cast<std::size_t>(ny_) + static_cast<std::size_t>(cell_y(p.y()))) *
                               static_cast<std::size_t>(nx_) + static_cast<std::size_t>(cell_x(p.x()));
  if (count_[cell] >= slots_per_cell) throw std::logic_error("deposition: more than 8 centres in one cell");
  slots_[cell * slots_per_cell + count_[cell]++] = static_cast<Index>(x_.size());
  x_.push_back(p);
  z_highest_ = std::max(z_highest_, p.z());
}

Vec3 Deposition::drop_point() {
  const double start = std::max(z_highest_, lo_.z()) + 2.0 * d_;
  if (cylinder_) {
    const double rho = drop_radius_ * std::sqrt(random_.uniform()), angle = two_pi * random_.uniform();
    return Vec3(axis_.x() + rho * std::cos(angle), axis_.y() + rho * std::sin(angle), start);
  }
  const Vec3 lo = (region_.min.array() + r_).matrix(), hi = (region_.max.array() - r_).matrix();
  const double x = lo.x() + (hi.x() - lo.x()) * random_.uniform();
  const double y = lo.y() + (hi.y() - lo.y()) * random_.uniform();
  return Vec3(x, y, start);
}

/// The motion of a frictionless sphere under gravity with unilateral contacts: the
/// projection of gravity onto the cone of allowed directions. It is found by trying
/// the subsets of the active contacts that stay closed, smallest first: the one whose
/// contact forces are all compressive and that opens none of the others.
Deposition::Motion Deposition::descend(const Vec3& p, const Active& active) const {
  constexpr double tolerance = 1e-12;  // contact forces a hair below zero are rounding
  // An open contact may not close, however slowly: a slow closing would stall the path
  // at every step (roll's slack), so a contact closing faster than rounding stays on.
  constexpr double opening = 1e-14;
  const Vec3 g(0, 0, -1);
  const int n = static_cast<int>(active.size());
  std::array<Vec3, 8> normals;
  for (int i = 0; i < n; ++i) normals[static_cast<std::size_t>(i)] = normal(active[static_cast<std::size_t>(i)], p);

  Motion m;
  const auto check = [&](const std::array<int, 3>& on, int count, const Vec3& v, const double* lambda) {
    for (int k = 0; k < count; ++k)
      if (lambda[k] < -tolerance) return false;
    for (int i = 0; i < n; ++i) {
      if (std::find(on.begin(), on.begin() + count, i) != on.begin() + count) continue;
      if (v.dot(normals[static_cast<std::size_t>(i)]) < -opening) return false;
    }
    m.valid = true;
    m.count = count;
    for (int k = 0; k < count; ++k) m.on[static_cast<std::size_t>(k)] = active[static_cast<std::size_t>(on[static_cast<std::size_t>(k)])];
    m.v = v;
    m.rest = count == 3 || v.norm() < 1e-10;
    return true;
  };

  if (check({}, 0, g, nullptr)) return m;
  for (int a = 0; a < n; ++a) {
    const Vec3& na = normals[static_cast<std::size_t>(a)];
    const double lambda[1] = {-g.dot(na)};
    if (check({a}, 1, g + lambda[0] * na, lambda)) return m;
  }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const Vec3 &na = normals[static_cast<std::size_t>(a)], &nb = normals[static_cast<std::size_t>(b)];
      const double c = na.dot(nb), det = 1.0 - c * c;
      if (det < 1e-10) continue;
      const double ra = -g.dot(na), rb = -g.dot(nb);
      const double lambda[2] = {(ra - c * rb) / det, (rb - c * ra) / det};
      if (check({a, b}, 2, g + lambda[0] * na + lambda[1] * nb, lambda)) return m;
    }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) {
        Eigen::Matrix3d M;
        M << normals[static_cast<std::size_t>(a)], normals[static_cast<std::size_t>(b)], normals[static_cast<std::size_t>(c)];
        if (std::abs(M.determinant()) < 1e-8) continue;
        const Vec3 l = M.partialPivLu().solve(-g);
        const double lambda[3] = {l[0], l[1], l[2]};
        if (check({a, b, c}, 3, Vec3::Zero(), lambda)) return m;
      }
  return m;  // not valid: degenerate contacts
}

bool Deposition::fits(const Vec3& p) const {
  bool ok = true;
  const double closest = d_ * (1.0 - 1e-10);
  for_each_near(p, d_, [&](Index k) {
    if ((p - x_[static_cast<std::size_t>(k)]).squaredNorm() < closest * closest) ok = false;
  });
  for (const Plane& plane : planes_)
    if (plane.gap(p) < -1e-10 * d_) ok = false;
  return ok;
}

bool Deposition::roll(Vec3& p) {
  constexpr int max_segments = 100;
  const double touching = 1e-9 * d_;   // a constraint this close stays active
  // A new contact is where a gap falls below -slack, not 0: rounding noise in a gap
  // that stays zero along the path (a circle in a wall's plane) never stops it.
  const double slack = 1e-12 * d_, sphere_slack = 2.0 * d_ * slack;  // gap; |p - c|^2 - d^2
  Active active;
  for (int segment = 0; segment < max_segments; ++segment) {
    if (active.size() > 8) return false;
    const Motion motion = descend(p, active);
    if (!motion.valid) return false;
    if (motion.rest) return fits(p);
    const auto on = [&](int id) {
      return std::find(motion.on.begin(), motion.on.begin() + motion.count, id) != motion.on.begin() + motion.count;
    };
    const auto was_active = [&](int id) { return std::find(active.begin(), active.end(), id) != active.end(); };
    int spheres = 0;
    for (int k = 0; k < motion.count; ++k) spheres += motion.on[static_cast<std::size_t>(k)] >= 0;

    int hit = std::numeric_limits<int>::min();
    if (spheres == 0) {
      // Free fall, or sliding down vertical walls: straight down to the first sphere or the floor.
      if (std::abs(motion.v.z()) < (1 - 1e-9) * motion.v.norm()) return false;  // walls are vertical
      double best = p.z() - planes_[0].point.z();
      Vec3 landing(p.x(), p.y(), planes_[0].point.z());
      hit = -1;
      const int ix = cell_x(p.x()), iy = cell_y(p.y());
      for (int iz = std::min(cell_z(p.z() + d_), layers_ - 1); iz >= 0; --iz) {
        // Spheres in this layer and below land the falling one at most at z(layer top) + d.
        if (lo_.z() + (iz + 2) * d_ < p.z() - best) break;
        for (int jy = std::max(iy - 1, 0); jy <= std::min(iy + 1, ny_ - 1); ++jy)
          for (int jx = std::max(ix - 1, 0); jx <= std::min(ix + 1, nx_ - 1); ++jx) {
            const std::size_t cell = (static_cast<std::size_t>(iz) * static_cast<std::size_t>(ny_) + static_cast<std::size_t>(jy)) *
                                         static_cast<std::size_t>(nx_) + static_cast<std::size_t>(jx);
            for (int s = 0; s < count_[cell]; ++s) {
              const Index k = slots_[cell * slots_per_cell + static_cast<std::size_t>(s)];
              if (was_active(k)) continue;
              const Vec3& c = x_[static_cast<std::size_t>(k)];
              const double h2 = (p.x() - c.x()) * (p.x() - c.x()) + (p.y() - c.y()) * (p.y() - c.y());
              if (h2 >= d_ * d_) continue;
              const double z_contact = c.z() + std::sqrt(d_ * d_ - h2);
              const double t = p.z() - z_contact;
              if (t < -touching || t >= best) continue;
              best = std::max(t, 0.0);
              landing.z() = std::min(z_contact, p.z());
              hit = k;
            }
          }
      }
      p = landing;
    } else {
      // A circle: over one sphere (a meridian), in the groove of two, or along a wall.
      Vec3 m, axis;
      double rho = 0;
      std::vector<std::array<double, 3>> ends;  // h(phi) = A cos + B sin + C: motion ends where one falls through 0
      const int j = motion.on[0] >= 0 ? motion.on[0] : motion.on[1];
      const Vec3& cj = x_[static_cast<std::size_t>(j)];
      Vec3 u, w;
      if (motion.count == 1) {
        m = cj;
        rho = d_;
        u = (p - m).normalized();
        w = (motion.v - motion.v.dot(u) * u).normalized();
        ends.push_back({u.z(), w.z(), 0.0});  // leaves the sphere at its equator
      } else if (motion.count == 2 && spheres == 2) {
        const Vec3& ck = x_[static_cast<std::size_t>(motion.on[0] == j ? motion.on[1] : motion.on[0])];
        m = 0.5 * (cj + ck);
        const Vec3 a = m - cj;
        const double a2 = a.squaredNorm();
        if (d_ * d_ - a2 < 1e-12 * d_ * d_) return false;
        rho = std::sqrt(d_ * d_ - a2);
        axis = a / std::sqrt(a2);
        u = (p - m) - (p - m).dot(axis) * axis;
        u.normalize();
        w = motion.v - motion.v.dot(axis) * axis;
        w = (w - w.dot(u) * u).normalized();
        // Contact forces: lambda_j,k ~ e_z / rho +- a_z / |a|^2 with e the unit offset from m.
        ends.push_back({u.z(), w.z(), rho * a.z() / a2});
        ends.push_back({u.z(), w.z(), -rho * a.z() / a2});
      } else if (motion.count == 2 && spheres == 1) {
        const int wall = motion.on[0] < 0 ? motion.on[0] : motion.on[1];
        const Plane& plane = planes_[static_cast<std::size_t>(-wall - 1)];
        const double s = plane.gap(cj);
        if (d_ * d_ - s * s < 1e-12 * d_ * d_) return false;
        rho = std::sqrt(d_ * d_ - s * s);
        m = cj - s * plane.normal;
        axis = plane.normal;
        u = (p - m) - (p - m).dot(axis) * axis;
        u.normalize();
        w = motion.v - motion.v.dot(axis) * axis;
        w = (w - w.dot(u) * u).normalized();
        ends.push_back({u.z(), w.z(), 0.0});                               // the sphere's force
        ends.push_back({s * u.z(), s * w.z(), rho * plane.normal.z()});    // the wall's
      } else {
        return false;
      }
      if (!u.allFinite() || !w.allFinite()) return false;
      ends.push_back({-w.z(), u.z(), 0.0});  // the circle's lowest point: descent ends

      double phi_end = two_pi;
      for (const auto& e : ends) phi_end = std::min(phi_end, first_downward_crossing(e[0], e[1], e[2], 1e-12, two_pi, false));
      double phi_hit = infinity;
      for_each_near(m, rho + d_, [&](Index k) {
        if (on(k)) return;
        const Vec3 mc = m - x_[static_cast<std::size_t>(k)];
        const double dist2 = mc.squaredNorm();
        if (dist2 >= (rho + d_) * (rho + d_)) return;
        const double phi = first_downward_crossing(2 * rho * u.dot(mc), 2 * rho * w.dot(mc),
                                                   dist2 + rho * rho - d_ * d_ + sphere_slack, 0.0,
                                                   std::min(phi_end, phi_hit), true);
        if (phi < phi_hit) phi_hit = phi, hit = k;
      });
      for (std::size_t q = 0; q < planes_.size(); ++q) {
        const int id = -static_cast<int>(q) - 1;
        const Plane& plane = planes_[q];
        const double C = plane.gap(m);
        if (on(id) || C > rho + touching) continue;
        const double phi = first_downward_crossing(rho * u.dot(plane.normal), rho * w.dot(plane.normal), C + slack, 0.0,
                                                   std::min(phi_end, phi_hit), true);
        if (phi < phi_hit) phi_hit = phi, hit = id;
      }
      const double phi = std::min(phi_hit, phi_end);
      if (!(phi_hit <= phi_end)) hit = std::numeric_limits<int>::min();
      if (!std::isfinite(phi)) return false;
      p = m + rho * (std::cos(phi) * u + std::sin(phi) * w);
    }

    Active next(motion.on.begin(), motion.on.begin() + motion.count);
    if (hit != std::numeric_limits<int>::min()) next.push_back(hit);
    for (int id : active)
      if (!on(id) && id != hit && gap(id, p) < touching) next.push_back(id);
    active = std::move(next);
  }
  return false;
}

std::vector<Vec3> Deposition::run() {
  const double sphere_volume = pi * d_ * d_ * d_ / 6.0;
  const double area = region_.volume() / (region_.top() - region_.bottom());
  // The pile is full once this many drops in a row came to rest a diameter above the top.
  const std::size_t full_after = std::max<std::size_t>(32, static_cast<std::size_t>(area / (d_ * d_)));
  // A generous cap: the region at its densest, a few layers above its top, thrice over.
  const auto max_drops = static_cast<std::size_t>(
      3.0 * (region_.volume() / sphere_volume + 10.0 * static_cast<double>(full_after)) + 1000.0);
  std::size_t above = 0, retried = 0;
  for (std::size_t drop = 0; drop < max_drops && above < full_after; ++drop) {
    Vec3 p = drop_point();
    if (!roll(p)) {
      ++retried;
      continue;
    }
    insert(p);
    above = p.z() > z_cut_ + d_ ? above + 1 : 0;
  }
  if (above < full_after || retried > max_drops / 10)
    throw std::logic_error("deposition did not fill the region (" + std::to_string(x_.size()) + " spheres, " +
                           std::to_string(retried) + " drops retried)");
  std::vector<Vec3> inside;
  for (const Vec3& p : x_)
    if (p.z() <= z_cut_ + 1e-12 * d_) inside.push_back(p);  // stacked exactly to the top: rounding
  return inside;
}

// --------------------------------------------------------- connectivity graph

/// Compressed adjacency of the pairs graph.
struct Graph {
  std::vector<std::size_t> start;  ///< neighbours of i: adjacent[start[i] .. start[i + 1])
  std::vector<Index> adjacent;
  std::size_t size() const { return start.size() - 1; }
};

Graph build_graph(std::size_t n, const std::vector<std::pair<Index, Index>>& pairs) {
  Graph g;
  g.start.assign(n + 1, 0);
  for (const auto& [i, j] : pairs) ++g.start[static_cast<std::size_t>(i) + 1], ++g.start[static_cast<std::size_t>(j) + 1];
  for (std::size_t i = 0; i < n; ++i) g.start[i + 1] += g.start[i];
  g.adjacent.resize(g.start[n]);
  std::vector<std::size_t> fill(g.start.begin(), g.start.end() - 1);
  for (const auto& [i, j] : pairs) {
    g.adjacent[fill[static_cast<std::size_t>(i)]++] = j;
    g.adjacent[fill[static_cast<std::size_t>(j)]++] = i;
  }
  return g;
}

/// Articulation points of the graph of the alive vertices (Tarjan, with an explicit stack).
std::vector<char> articulation_points(const Graph& g, const std::vector<char>& alive) {
  const std::size_t n = g.size();
  std::vector<char> cut(n, 0);
  std::vector<std::int64_t> discovered(n, -1), low(n, 0);
  std::vector<Index> parent(n, -1);
  struct Frame {
    Index vertex;
    std::size_t edge;
  };
  std::vector<Frame> stack;
  std::int64_t time = 0;
  for (std::size_t root = 0; root < n; ++root) {
    if (!alive[root] || discovered[root] >= 0) continue;
    discovered[root] = low[root] = time++;
    stack.push_back({static_cast<Index>(root), g.start[root]});
    int root_children = 0;
    while (!stack.empty()) {
      const auto v = static_cast<std::size_t>(stack.back().vertex);
      if (stack.back().edge < g.start[v + 1]) {
        const auto w = static_cast<std::size_t>(g.adjacent[stack.back().edge++]);
        if (!alive[w]) continue;
        if (discovered[w] < 0) {
          parent[w] = static_cast<Index>(v);
          discovered[w] = low[w] = time++;
          stack.push_back({static_cast<Index>(w), g.start[w]});
        } else if (static_cast<Index>(w) != parent[v]) {
          low[v] = std::min(low[v], discovered[w]);
        }
        continue;
      }
      stack.pop_back();
      if (parent[v] < 0) continue;
      const auto u = static_cast<std::size_t>(parent[v]);
      low[u] = std::min(low[u], low[v]);
      if (u == root) ++root_children;
      else if (low[v] >= discovered[u]) cut[u] = 1;
    }
    if (root_children > 1) cut[root] = 1;
  }
  return cut;
}

/// Breadth-first labels of the connected components of the alive vertices (-1: dead).
std::vector<Index> components(const Graph& g, const std::vector<char>& alive, Index& count) {
  std::vector<Index> label(g.size(), -1);
  std::vector<Index> queue;
  count = 0;
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (!alive[s] || label[s] >= 0) continue;
    label[s] = count;
    queue.assign(1, static_cast<Index>(s));
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const auto v = static_cast<std::size_t>(queue[head]);
      for (std::size_t e = g.start[v]; e < g.start[v + 1]; ++e) {
        const auto w = static_cast<std::size_t>(g.adjacent[e]);
        if (alive[w] && label[w] < 0) label[w] = count, queue.push_back(static_cast<Index>(w));
      }
    }
    ++count;
  }
  return label;
}

/// Random removal of vertices that keeps the alive graph connected, down to `keep`.
/// Each batch starts from exact articulation points (Tarjan); its first removal is
/// safe by them, every further one is checked locally: the removed vertex's
/// neighbours must still reach each other (a bounded search), which is exactly the
/// condition for the graph to stay connected. A vertex the search cannot decide
/// waits for the next batch.
class Removal {
 public:
  Removal(const Graph& g, std::vector<char>& alive, Random& random) : g_(g), alive_(alive), random_(random) {
    mark_.assign(g.size(), 0);
  }

  void down_to(std::size_t keep) {
    std::size_t alive_count = static_cast<std::size_t>(std::count(alive_.begin(), alive_.end(), 1));
    std::vector<Index> candidates;
    while (alive_count > keep) {
      const std::vector<char> cut = articulation_points(g_, alive_);
      candidates.clear();
      for (std::size_t i = 0; i < g_.size(); ++i)
        if (alive_[i] && !cut[i]) candidates.push_back(static_cast<Index>(i));
      for (std::size_t i = candidates.size(); i > 1; --i) std::swap(candidates[i - 1], candidates[random_.below(i)]);
      const std::size_t quota = std::min(alive_count - keep, std::max<std::size_t>(16, alive_count / 32));
      std::size_t removed = 0;
      for (const Index b : candidates) {
        if (removed == quota) break;
        if (removed == 0 || neighbours_stay_connected(b)) {
          alive_[static_cast<std::size_t>(b)] = 0;
          ++removed;
        }
      }
      if (removed == 0) throw std::logic_error("packing removal: no removable particle in a connected graph");
      alive_count -= removed;
    }
  }

 private:
  bool neighbours_stay_connected(Index b) {
    const auto v = static_cast<std::size_t>(b);
    std::size_t open = 0;  // alive neighbours not reached yet
    Index first = -1;
    for (std::size_t e = g_.start[v]; e < g_.start[v + 1]; ++e)
      if (alive_[static_cast<std::size_t>(g_.adjacent[e])]) {
        ++open;
        if (first < 0) first = g_.adjacent[e];
      }
    if (open <= 1) return true;  // a leaf
    constexpr std::size_t budget = 512;
    ++stamp_;
    const std::uint32_t reached = stamp_;
    // Mark the neighbours as targets with a second stamp.
    const std::uint32_t target = ++stamp_;
    for (std::size_t e = g_.start[v]; e < g_.start[v + 1]; ++e)
      if (alive_[static_cast<std::size_t>(g_.adjacent[e])]) mark_[static_cast<std::size_t>(g_.adjacent[e])] = target;
    queue_.assign(1, first);
    mark_[static_cast<std::size_t>(first)] = reached;
    --open;
    for (std::size_t head = 0; head < queue_.size() && queue_.size() <= budget; ++head) {
      const auto x = static_cast<std::size_t>(queue_[head]);
      for (std::size_t e = g_.start[x]; e < g_.start[x + 1]; ++e) {
        const auto y = static_cast<std::size_t>(g_.adjacent[e]);
        if (y == v || !alive_[y] || mark_[y] == reached) continue;
        if (mark_[y] == target && --open == 0) return true;
        mark_[y] = reached;
        queue_.push_back(static_cast<Index>(y));
      }
    }
    return false;
  }

  const Graph& g_;
  std::vector<char>& alive_;
  Random& random_;
  std::vector<std::uint32_t> mark_;
  std::uint32_t stamp_ = 0;
  std::vector<Index> queue_;
};

}  // namespace

// ------------------------------------------------------------------ public

namespace {

/// The region and diameter deposit_spheres accepts; throws Error otherwise.
void check_deposition(const PackingRegion& region, double diameter) {
  region.validate();
  if (!(diameter > 0) || !std::isfinite(diameter))
    throw Error("diameter must be > 0, got " + number_text(diameter) + " m");
  const double width = region.kind != PackingRegion::Kind::cylinder
                           ? std::min((region.max - region.min).head<2>().minCoeff(), region.max.z() - region.min.z())
                           : std::min(2.0 * region.radius, region.height);
  if (width < diameter)
    throw Error("region " + region.describe() + " is too small for one particle of diameter " +
                number_text(diameter) + " m");
  constexpr double max_particles = 2e7;  // beyond this it is a unit mistake, not a scene
  const double estimate = 0.6 * region.volume() / (pi * diameter * diameter * diameter / 6.0);
  if (estimate > max_particles)
    throw Error("region " + region.describe() + " holds about " + number_text(estimate) +
                " particles of diameter " + number_text(diameter) + " m (more than " + number_text(max_particles) +
                "); check the units");
}

}  // namespace

namespace {

/// A mesh region's packing: its bounding box's, cut to the spheres wholly inside the
/// surface, keeping the largest group of spheres closer than `touching` (a cut through a
/// narrow part may leave islands).
std::vector<Vec3> cut_to_surface(const PackingRegion& region, double diameter, double touching,
                                 const std::vector<Vec3>& filled) {
  std::vector<Vec3> inside;
  for (const Vec3& x : filled)
    if (region.contains_sphere(x, 0.5 * diameter, 1e-9 * diameter)) inside.push_back(x);
  if (inside.empty())
    throw Error("region " + region.describe() + " holds no sphere of diameter " + number_text(diameter) +
                " m wholly inside its surface");
  const auto pairs = pairs_within(inside, touching);
  std::vector<Index> group(inside.size());
  std::iota(group.begin(), group.end(), 0);
  const std::function<Index(Index)> root = [&](Index i) { return group[i] == i ? i : group[i] = root(group[i]); };
  for (const auto& [i, j] : pairs) group[root(i)] = root(j);
  std::vector<std::size_t> size(inside.size(), 0);
  for (std::size_t i = 0; i < inside.size(); ++i) ++size[root(static_cast<Index>(i))];
  const auto largest = static_cast<Index>(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<Vec3> kept;
  for (std::size_t i = 0; i < inside.size(); ++i)
    if (root(static_cast<Index>(i)) == largest) kept.push_back(inside[i]);
  return kept;
}

}  // namespace

std::vector<Vec3> deposit_spheres(const PackingRegion& region, double diameter, std::uint64_t seed) {
  check_deposition(region, diameter);
  if (region.kind != PackingRegion::Kind::mesh) return Deposition(region, diameter, seed).run();
  return cut_to_surface(region, diameter, diameter * (1.0 + 1e-6),
                        Deposition(PackingRegion::box(region.min, region.max), diameter, seed).run());
}

std::vector<Vec3> settle_spheres(const PackingRegion& region, double diameter, std::uint64_t seed) {
  check_deposition(region, diameter);
  if (region.kind != PackingRegion::Kind::mesh) return detail::settle_in(region, diameter, seed);
  // Settled spheres sit up to a few shell gaps apart where they touch.
  return cut_to_surface(region, diameter, diameter * (1.0 + 4.0 * detail::shell_gap),
                        detail::settle_in(PackingRegion::box(region.min, region.max), diameter, seed));
}

PackingResult generate_packing(const PackingRequest& request) {
  const auto positive = [](double x, const char* what, const char* unit) {
    if (!(x > 0) || !std::isfinite(x))
      throw Error(std::string(what) + " must be > 0, got " + number_text(x) + " " + unit);
  };
  positive(request.target_density, "target density", "kg/m3");
  positive(request.particle_density, "particle density", "kg/m3");
  if (!(request.bond_distance >= 1.0) || !std::isfinite(request.bond_distance))
    throw Error("bond distance must be >= 1 diameter (touching spheres are neighbours), got " +
                number_text(request.bond_distance));

  check_deposition(request.region, request.diameter);
  const double volume = request.region.volume();
  const double mass = request.particle_density * pi * std::pow(request.diameter, 3) / 6.0;
  const double density_of = mass / volume;  // of one particle
  const double target = request.target_density;
  // Removal keeps the packing connected down to a single particle (every connected
  // graph of two or more vertices has two that are no articulation point), so the
  // lower limits are one particle and the 1% resolution of the particle count.
  const double wanted = target / density_of;
  if (target < density_of / 1.01)
    throw Error("target " + density_text(target) + " kg/m3 is below the lowest density reachable in this region, " +
                density_text(density_of) + " kg/m3 (a single particle of diameter " + number_text(request.diameter) +
                " m in " + request.region.describe() + ")");
  if (std::abs(std::round(wanted) - wanted) > 0.01 * wanted) {
    const double below = std::floor(wanted), above = below + 1;
    throw Error("target " + density_text(target) + " kg/m3 cannot be met within 1% in " + request.region.describe() +
                ": " + number_text(below) + " particles give " + density_text(below * density_of) + " kg/m3, " +
                number_text(above) + " give " + density_text(above * density_of) +
                " kg/m3; use a larger region or smaller particles");
  }

  PackingResult result;
  result.radius = request.diameter / 2;
  const bool settled = request.method == PackingMethod::settling;
  std::vector<Vec3> centres = settled ? settle_spheres(request.region, request.diameter, request.seed)
                                      : deposit_spheres(request.region, request.diameter, request.seed);
  result.deposited = centres.size();
  result.deposited_density = static_cast<double>(centres.size()) * density_of;
  result.deposited_solid_fraction = result.deposited_density / request.particle_density;
  if (result.deposited_density < 0.99 * target)
    throw Error("target " + density_text(target) + " kg/m3 is above the " + density_text(result.deposited_density) +
                " kg/m3 the " + (settled ? "settling" : "deposition") + " reached in this region (" +
                request.region.describe() + ", solid fraction " +
                number_text(std::round(result.deposited_solid_fraction * 1000) / 1000) +
                "; walls lower the density near them): lower the target, " +
                (settled ? "" : "settle the packing (method = \"settling\", denser), ") +
                "or use a larger region or smaller particles");

  const Graph graph = build_graph(centres.size(), pairs_within(centres, request.bond_distance * request.diameter));
  std::vector<char> alive(centres.size(), 1);
  // The deposited graph is connected but for rare loners (a sphere on the floor that
  // nothing touched): keep the largest component, the one first deposited on a tie.
  Index count = 0;
  std::vector<Index> label = components(graph, alive, count);
  if (count > 1) {
    std::vector<std::size_t> size(static_cast<std::size_t>(count), 0);
    for (const Index l : label)
      if (l >= 0) ++size[static_cast<std::size_t>(l)];
    const auto largest = static_cast<Index>(std::max_element(size.begin(), size.end()) - size.begin());
    for (std::size_t i = 0; i < centres.size(); ++i) alive[i] = label[i] == largest;
  }
  const auto connected = static_cast<std::size_t>(std::count(alive.begin(), alive.end(), 1));
  auto keep = static_cast<std::size_t>(std::llround(wanted));
  if (keep > connected) {
    if (static_cast<double>(connected) * density_of < 0.99 * target)
      throw Error("target " + density_text(target) + " kg/m3 is above the " +
                  density_text(static_cast<double>(connected) * density_of) +
                  " kg/m3 the connected part of the " + (settled ? "settling" : "deposition") +
                  " reached in this region (" + request.region.describe() +
                  ")");
    keep = connected;
  }
  // Removal draws from its own stream, so that the deposition does not shift it.
  Random random(request.seed ^ 0x9e3779b97f4a7c15ull);
  Removal(graph, alive, random).down_to(keep);

  label = components(graph, alive, count);
  if (count != 1) throw std::logic_error("packing removal left " + std::to_string(count) + " components");
  std::size_t neighbours = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (!alive[i]) continue;
    result.centres.push_back(centres[i]);
    for (std::size_t e = graph.start[i]; e < graph.start[i + 1]; ++e)
      neighbours += alive[static_cast<std::size_t>(graph.adjacent[e])] ? 1 : 0;
  }
  result.removed = centres.size() - result.centres.size();
  result.achieved_density = static_cast<double>(result.centres.size()) * density_of;
  result.solid_fraction = result.achieved_density / request.particle_density;
  result.coordination_number = static_cast<double>(neighbours) / static_cast<double>(result.centres.size());
  return result;
}

std::vector<std::pair<Index, Index>> pairs_within(const std::vector<Vec3>& centres, double distance) {
  std::vector<std::pair<Index, Index>> pairs;
  if (centres.empty() || !(distance > 0)) return pairs;
  if (centres.size() > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    throw Error("pairs_within: too many points");
  const double limit2 = distance * distance * (1.0 + 2e-9);
  // A dense grid of cells of edge `distance` over the points' bounds, filled by a counting
  // sort, when it has not many more cells than points (a packing); each point looks in the
  // 27 cells around its own.
  Vec3 lo = centres.front(), hi = centres.front();
  for (const Vec3& x : centres) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const Vec3 span = (hi - lo) / distance;
  if ((span.array() < 1e6).all()) {
    const std::int64_t nx = static_cast<std::int64_t>(span.x()) + 1, ny = static_cast<std::int64_t>(span.y()) + 1,
                       nz = static_cast<std::int64_t>(span.z()) + 1;
    if (static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz) <=
        4.0 * static_cast<double>(centres.size()) + 64.0) {
      const auto axis = [&](double x, double origin, std::int64_t n) {
        return std::clamp<std::int64_t>(static_cast<std::int64_t>((x - origin) / distance), 0, n - 1);
      };
      const std::size_t count = centres.size();
      std::vector<std::int64_t> cx(count), cy(count), cz(count);
      std::vector<std::size_t> start(static_cast<std::size_t>(nx * ny * nz) + 1, 0), order(count);
      for (std::size_t i = 0; i < count; ++i) {
        cx[i] = axis(centres[i].x(), lo.x(), nx);
        cy[i] = axis(centres[i].y(), lo.y(), ny);
        cz[i] = axis(centres[i].z(), lo.z(), nz);
        ++start[static_cast<std::size_t>((cz[i] * ny + cy[i]) * nx + cx[i]) + 1];
      }
      std::partial_sum(start.begin(), start.end(), start.begin());
      {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::size_t i = 0; i < count; ++i)
          order[fill[static_cast<std::size_t>((cz[i] * ny + cy[i]) * nx + cx[i])]++] = i;
      }
      for (std::size_t i = 0; i < count; ++i) {
        const std::size_t first = pairs.size();
        for (std::int64_t z = std::max<std::int64_t>(cz[i] - 1, 0); z <= std::min(cz[i] + 1, nz - 1); ++z)
          for (std::int64_t y = std::max<std::int64_t>(cy[i] - 1, 0); y <= std::min(cy[i] + 1, ny - 1); ++y)
            for (std::int64_t x = std::max<std::int64_t>(cx[i] - 1, 0); x <= std::min(cx[i] + 1, nx - 1); ++x) {
              const auto c = static_cast<std::size_t>((z * ny + y) * nx + x);
              for (std::size_t q = start[c]; q < start[c + 1]; ++q) {
                const std::size_t j = order[q];
                if (j > i && (centres[i] - centres[j]).squaredNorm() < limit2)
                  pairs.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
              }
            }
        std::sort(pairs.begin() + static_cast<std::ptrdiff_t>(first), pairs.end());
      }
      return pairs;
    }
  }
  // Scattered points: sort by cell key, then look up the 27 cells around each point.
  using Key = std::array<std::int64_t, 3>;
  const auto key_of = [&](const Vec3& x) {
    return Key{static_cast<std::int64_t>(std::floor(x.x() / distance)), static_cast<std::int64_t>(std::floor(x.y() / distance)),
               static_cast<std::int64_t>(std::floor(x.z() / distance))};
  };
  std::vector<std::pair<Key, Index>> cells(centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i) cells[i] = {key_of(centres[i]), static_cast<Index>(i)};
  std::sort(cells.begin(), cells.end());
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Key k = key_of(centres[i]);
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const Key n{k[0] + dx, k[1] + dy, k[2] + dz};
          auto it = std::lower_bound(cells.begin(), cells.end(), std::pair<Key, Index>{n, -1});
          for (; it != cells.end() && it->first == n; ++it) {
            const auto j = static_cast<std::size_t>(it->second);
            if (j > i && (centres[i] - centres[j]).squaredNorm() < limit2)
              pairs.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
          }
        }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// --------------------------------------------------------------- CSV reader

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const auto comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

}  // namespace

PackingFile read_packing_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error("packing file '" + path.string() + "': cannot open it");
  const auto fail = [&](std::size_t line, const std::string& message) {
    return Error(path.string() + ":" + std::to_string(line) + ": " + message);
  };
  PackingFile file;
  std::array<std::size_t, 4> column{};  // of x, y, z, radius
  std::size_t width = 0;
  bool header = false;
  std::string text;
  for (std::size_t line = 1; std::getline(in, text); ++line) {
    const std::string_view content = trim(text);
    if (content.empty() || content.front() == '#') continue;
    const std::vector<std::string_view> fields = split(content);
    if (!header) {
      static const char* names[4] = {"x", "y", "z", "radius"};
      for (std::size_t k = 0; k < 4; ++k) {
        const auto it = std::find(fields.begin(), fields.end(), names[k]);
        if (it == fields.end())
          throw fail(line, std::string("the header must name the columns x, y, z and radius; it has no '") + names[k] +
                               "' (got \"" + std::string(content) + "\")");
        column[k] = static_cast<std::size_t>(it - fields.begin());
      }
      width = fields.size();
      header = true;
      continue;
    }
    if (fields.size() != width)
      throw fail(line, "expected " + std::to_string(width) + " comma-separated values like the header, got " +
                           std::to_string(fields.size()));
    double value[4];
    for (std::size_t k = 0; k < 4; ++k) {
      const std::string_view f = fields[column[k]];
      const auto r = std::from_chars(f.data(), f.data() + f.size(), value[k]);
      if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size() || !std::isfinite(value[k]))
        throw fail(line, "column " + std::to_string(column[k] + 1) + " is not a finite number: '" + std::string(f) + "'");
    }
    if (!(value[3] > 0)) throw fail(line, "radius must be > 0, got " + number_text(value[3]));
    file.centres.emplace_back(value[0], value[1], value[2]);
    file.radii.push_back(value[3]);
  }
  if (!header) throw Error("packing file '" + path.string() + "': no header line (x,y,z,radius)");
  if (file.centres.empty()) throw Error("packing file '" + path.string() + "': no spheres after the header");
  return file;
}

}  // namespace firn
