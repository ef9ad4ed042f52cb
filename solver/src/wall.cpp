#include <firn/wall.hpp>

#include <cmath>

namespace firn {

std::optional<WallGeometryHit> Wall::hit(const Vec3& x, double r) const {
  if (kind == Kind::plane) {
    const double h = (x - plane.point).dot(plane.normal);
    if (h >= r || h <= -r) return std::nullopt;  // behind the plane counts as no contact
    if (plane.half_u > 0.0) {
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

void Wall::translate(const Vec3& dx) {
  plane.point += dx;
  cylinder.point += dx;
}

}  // namespace firn
