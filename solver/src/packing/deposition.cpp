// Ballistic deposition: spheres dropped one by one and rolled down until they rest on three
// (drop and roll), and the settled alternative's entry; a mesh region is filled as its box and
// cut to its surface. Sequential, on the seeded engine alone: a seed gives bit-identical centres.
#include <firn/packing.hpp>

#include "internal.hpp"

#include "../seeded_random.hpp"
#include "../settling.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

namespace firn {

using detail::density_text;
using detail::number_text;
using detail::vec_text;
using detail::check_deposition;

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

}  // namespace

void detail::check_deposition(const PackingRegion& region, double diameter) {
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


namespace {

/// Which of n spheres belong to the largest group joined by `pairs` (the first such group on a tie).
std::vector<char> largest_group(std::size_t n, const std::vector<std::pair<Index, Index>>& pairs) {
  std::vector<Index> group(n);
  std::iota(group.begin(), group.end(), 0);
  const std::function<Index(Index)> root = [&](Index i) { return group[i] == i ? i : group[i] = root(group[i]); };
  for (const auto& [i, j] : pairs) group[root(i)] = root(j);
  std::vector<std::size_t> size(n, 0);
  for (std::size_t i = 0; i < n; ++i) ++size[root(static_cast<Index>(i))];
  const auto largest = static_cast<Index>(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<char> keep(n);
  for (std::size_t i = 0; i < n; ++i) keep[i] = root(static_cast<Index>(i)) == largest;
  return keep;
}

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
  const std::vector<char> keep = largest_group(inside.size(), pairs_within(inside, touching));
  std::vector<Vec3> kept;
  for (std::size_t i = 0; i < inside.size(); ++i)
    if (keep[i]) kept.push_back(inside[i]);
  return kept;
}

}  // namespace

std::vector<Vec3> deposit_spheres(const PackingRegion& region, double diameter, std::uint64_t seed) {
  check_deposition(region, diameter);
  if (region.kind != PackingRegion::Kind::mesh) return Deposition(region, diameter, seed).run();
  return cut_to_surface(region, diameter, diameter * (1.0 + 1e-6),
                        Deposition(PackingRegion::box(region.min, region.max), diameter, seed).run());
}

std::vector<Vec3> settle_spheres(const PackingRegion& region, double diameter, std::uint64_t seed,
                                 const PeriodicBox& periodic) {
  check_deposition(region, diameter);
  if (region.kind != PackingRegion::Kind::mesh) return detail::settle_in(region, diameter, seed, periodic);
  // Settled spheres sit up to a few shell gaps apart where they touch.
  return cut_to_surface(region, diameter, diameter * (1.0 + 4.0 * detail::shell_gap),
                        detail::settle_in(PackingRegion::box(region.min, region.max), diameter, seed));
}

namespace detail {

SizedSpheres settle_sized_spheres(const PackingRegion& region, const SizeDistribution& sizes, std::uint64_t seed,
                                  const PeriodicBox& periodic) {
  // The region must hold the largest sphere; the count is estimated with the sphere of the mean
  // volume (by number).
  check_deposition(region, sizes.largest());
  check_deposition(region, std::cbrt(6.0 * sizes.mean_volume() / pi));
  const bool mesh = region.kind == PackingRegion::Kind::mesh;
  Settled settled = settle_sized_in(mesh ? PackingRegion::box(region.min, region.max) : region, sizes, seed,
                                    mesh ? PeriodicBox{} : periodic);
  if (!mesh) return {std::move(settled.centres), std::move(settled.radii)};
  // As cut_to_surface, each sphere with its own radius.
  SizedSpheres inside;
  for (std::size_t i = 0; i < settled.centres.size(); ++i)
    if (region.contains_sphere(settled.centres[i], settled.radii[i], 1e-9 * sizes.largest())) {
      inside.centres.push_back(settled.centres[i]);
      inside.radii.push_back(settled.radii[i]);
    }
  if (inside.centres.empty())
    throw Error("region " + region.describe() + " holds no settled sphere wholly inside its surface");
  const std::vector<char> keep =
      largest_group(inside.centres.size(), pairs_closer_than(inside.centres, inside.radii, 1.0 + 4.0 * shell_gap));
  SizedSpheres kept;
  for (std::size_t i = 0; i < inside.centres.size(); ++i)
    if (keep[i]) {
      kept.centres.push_back(inside.centres[i]);
      kept.radii.push_back(inside.radii[i]);
    }
  return kept;
}

}  // namespace detail

}  // namespace firn
