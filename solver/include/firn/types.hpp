#pragma once
// Basic numeric types shared by the solver, the plugins and the app. SI units everywhere.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace firn {

using Vec3 = Eigen::Vector3d;
using Index = std::int32_t;

/// std::allocator with room for one element more than asked: a 4-double load at the last
/// Vec3 of an array (its 3 doubles and the next 8 bytes) stays inside the allocation, so the
/// contact and bond loops gather a Vec3 with one vector load (firn/lanes.hpp, gather_vec3s).
template <class T>
struct PaddedAllocator {
  using value_type = T;
  PaddedAllocator() = default;
  template <class U>
  PaddedAllocator(const PaddedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return std::allocator<T>{}.allocate(n + 1); }
  void deallocate(T* p, std::size_t n) noexcept { std::allocator<T>{}.deallocate(p, n + 1); }
  friend bool operator==(const PaddedAllocator&, const PaddedAllocator&) noexcept { return true; }
};

/// A per-particle array of vectors (positions, velocities, forces, ...).
using Vec3Array = std::vector<Vec3, PaddedAllocator<Vec3>>;

constexpr double pi = 3.14159265358979323846;

/// Thrown for invalid input the user can fix (bad parameter, missing plugin, ...).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace firn
