#include <firn/wall.hpp>

#include <cmath>

namespace firn {

void Wall::translate(const Vec3& dx) {
  plane.point += dx;
  cylinder.point += dx;
}

}  // namespace firn
