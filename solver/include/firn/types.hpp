#pragma once
// Basic numeric types shared by the solver, the plugins and the app. SI units everywhere.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>
#include <stdexcept>
#include <string>

namespace firn {

using Vec3 = Eigen::Vector3d;
using Index = std::int32_t;

constexpr double pi = 3.14159265358979323846;

/// Thrown for invalid input the user can fix (bad parameter, missing plugin, ...).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace firn
