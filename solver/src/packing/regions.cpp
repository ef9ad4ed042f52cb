// Packing regions: boxes, cylinders and closed meshes, their volumes, and what lies inside.
#include <firn/packing.hpp>

#include "internal.hpp"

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

}  // namespace firn
