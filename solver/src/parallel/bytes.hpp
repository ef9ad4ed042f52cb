#pragma once
// Plain values into a byte buffer and back, in the same order: the records ranks send each other
// (the buffers never leave one build of the program, so the layout is the machine's).
#include <firn/types.hpp>

#include <cstring>
#include <vector>

namespace firn::detail {

/// Appends plain values to a byte buffer, and reads them back in the same order.
struct Bytes {
  std::vector<char>& out;
  template <class T>
  void put(const T& v) {
    const std::size_t at = out.size();
    out.resize(at + sizeof(T));
    std::memcpy(out.data() + at, &v, sizeof(T));
  }
  void put(const Vec3& v) {
    put(v.x());
    put(v.y());
    put(v.z());
  }
  void put(const double* v, std::size_t n) {
    const std::size_t at = out.size();
    out.resize(at + n * sizeof(double));
    if (n > 0) std::memcpy(out.data() + at, v, n * sizeof(double));
  }
};
struct Reader {
  const std::vector<char>& in;
  std::size_t at = 0;
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  Vec3 vec() {
    const double x = get<double>(), y = get<double>(), z = get<double>();
    return Vec3(x, y, z);
  }
  void get(double* v, std::size_t n) {
    if (n > 0) std::memcpy(v, in.data() + at, n * sizeof(double));
    at += n * sizeof(double);
  }
  bool done() const { return at >= in.size(); }
};

}  // namespace firn::detail
