#pragma once
// The packings' random numbers (solver-internal): a seed means the same numbers everywhere.
#include <cstddef>
#include <cstdint>
#include <random>

namespace firn::detail {

/// The standard fixes mt19937_64's output but not its distributions' algorithms:
/// these two are written out so that a seed means the same numbers everywhere.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  ///< [0, 1)
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(engine_() % n); }  ///< bias < n / 2^64

 private:
  std::mt19937_64 engine_;
};

}  // namespace firn::detail
