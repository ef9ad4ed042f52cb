#pragma once
// Analytic walls: infinite or rectangular planes and cylinders. They meet the
// particles through the same contact law as particle pairs.
#include <firn/types.hpp>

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

  /// Contact of a sphere (centre x, radius r) with the wall, if it overlaps.
  std::optional<WallGeometryHit> hit(const Vec3& x, double r) const;
  void translate(const Vec3& dx);
};

}  // namespace firn
