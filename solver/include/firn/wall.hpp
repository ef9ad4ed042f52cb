#pragma once
// Analytic walls: infinite or rectangular planes and cylinders. They meet the
// particles through the same contact law as particle pairs.
#include <firn/types.hpp>

#include <cmath>
#include <optional>
#include <string>

namespace firn {

struct WallGeometryHit {
  Vec3 normal;     ///< unit, from the wall toward the particle centre
  double overlap;  ///< > 0 when touching
};

struct PlaneWall {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  ///< particles live on this side
  /// Optional finite extent: a rectangle centred on `point`, spanned by the two in-plane
  /// axes `axis_u` (unit) and normal x axis_u, with half sizes; zero means infinite.
  Vec3 axis_u = Vec3::UnitX();
  double half_u = 0.0, half_v = 0.0;
};

struct CylinderWall {
  Vec3 point = Vec3::Zero();   ///< a point on the axis (centre of the finite part)
  Vec3 axis = Vec3::UnitZ();
  double radius = 0.0;
  bool inside = true;          ///< true: particles inside (a container); false: outside (a post)
  double half_height = 0.0;    ///< zero means infinite
};

struct Wall {
  std::string name;
  enum class Kind { plane, cylinder } kind = Kind::plane;
  PlaneWall plane;
  CylinderWall cylinder;
  Index material = 0;
  Vec3 velocity = Vec3::Zero();  ///< translation, m/s
  Vec3 force = Vec3::Zero();     ///< force the particles exert on the wall at the last step

  /// Contact of a sphere (centre x, radius r) with the wall, if it overlaps (inline: called for
  /// every wall candidate every step).
  std::optional<WallGeometryHit> hit(const Vec3& x, double r) const;
  void translate(const Vec3& dx);
};

inline std::optional<WallGeometryHit> Wall::hit(const Vec3& x, double r) const {
  if (kind == Kind::plane) {
    const double h = (x - plane.point).dot(plane.normal);
    if (h >= r || h <= -r) return std::nullopt;  // behind the plane counts as no contact
    if (plane.half_u > 0.0) {
      // A rectangle meets spheres on its front only: a centre behind it came around an edge (a grain
      // spilling over a wall as high as the layer), and read as an overlap deeper than the radius it
      // would be thrown back at hundreds of m/s. An infinite plane is a half-space: there a centre
      // behind it is a deep overlap to push out.
      if (h <= 0.0) return std::nullopt;
      const Vec3 d = x - plane.point;
      const Vec3 v_axis = plane.normal.cross(plane.axis_u);
      if (std::abs(d.dot(plane.axis_u)) > plane.half_u || std::abs(d.dot(v_axis)) > plane.half_v) return std::nullopt;
    }
    return WallGeometryHit{plane.normal, r - h};
  }
  const CylinderWall& c = cylinder;
  const Vec3 d = x - c.point;
  const double along = d.dot(c.axis);
  if (c.half_height > 0.0 && std::abs(along) > c.half_height) return std::nullopt;
  const Vec3 radial = d - along * c.axis;
  const double rho = radial.norm();
  if (rho < 1e-300) return std::nullopt;  // on the axis: no defined normal
  const Vec3 out = radial / rho;
  if (c.inside) {
    const double overlap = rho + r - c.radius;
    if (overlap <= 0.0 || rho > c.radius + r) return std::nullopt;
    return WallGeometryHit{-out, overlap};
  }
  const double overlap = c.radius + r - rho;
  if (overlap <= 0.0 || rho < c.radius - r) return std::nullopt;
  return WallGeometryHit{out, overlap};
}

}  // namespace firn
