#pragma once
// Sums over the ranks that give the same bits whatever the order of the terms and however they
// are split over ranks: each term is rounded to a multiple of 2^(e - 100), e the exponent of the
// largest term of its sum on any rank, and the multiples are added exactly in 128-bit integers;
// the total is rounded to a double once. The error is at most (terms) x 2^-100 of the largest term.
#include <firn/communicator.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace firn::detail {

/// `terms(add)` calls add(k, value) for each term of sum k (< count); it is called twice (the
/// largest term first, then the sum). Every rank must call it. The sums go to `out`.
template <class Terms>
void exact_sums(Communicator& comm, std::size_t count, Terms&& terms, double* out) {
  std::vector<double> largest(count, 0.0);
  terms([&](std::size_t k, double v) { largest[k] = std::max(largest[k], std::fabs(v)); });  // NaN stays 0...
  std::vector<double> plain(count, 0.0);
  terms([&](std::size_t k, double v) { if (!std::isfinite(v)) plain[k] += v; });  // ...and comes through here
  comm.max(largest.data(), static_cast<int>(count));
  comm.sum(plain.data(), static_cast<int>(count));
  std::vector<int> exponent(count, 0);
  for (std::size_t k = 0; k < count; ++k) exponent[k] = largest[k] > 0.0 ? std::ilogb(largest[k]) : 0;
  __extension__ typedef unsigned __int128 Wide;
  std::vector<Wide> positive(count, 0), negative(count, 0);
  terms([&](std::size_t k, double v) {
    if (!std::isfinite(v) || v == 0.0) return;
    const double scaled = std::nearbyint(std::ldexp(std::fabs(v), 100 - exponent[k]));  // < 2^101, exact
    (v > 0.0 ? positive : negative)[k] += static_cast<Wide>(scaled);
  });
  // Over the ranks in 32-bit limbs (a limb's sum fits 64 bits for any rank count).
  std::vector<std::uint64_t> limbs(8 * count);
  for (std::size_t k = 0; k < count; ++k)
    for (int l = 0; l < 4; ++l) {
      limbs[8 * k + static_cast<std::size_t>(l)] = static_cast<std::uint64_t>(positive[k] >> (32 * l)) & 0xffffffffu;
      limbs[8 * k + 4 + static_cast<std::size_t>(l)] = static_cast<std::uint64_t>(negative[k] >> (32 * l)) & 0xffffffffu;
    }
  comm.sum(limbs.data(), static_cast<int>(limbs.size()));
  for (std::size_t k = 0; k < count; ++k) {
    Wide pos = 0, neg = 0;
    for (int l = 3; l >= 0; --l) {
      pos = (pos << 32) + limbs[8 * k + static_cast<std::size_t>(l)];
      neg = (neg << 32) + limbs[8 * k + 4 + static_cast<std::size_t>(l)];
    }
    const double magnitude = pos >= neg ? static_cast<double>(pos - neg) : -static_cast<double>(neg - pos);
    out[k] = plain[k] != 0.0 || std::isnan(plain[k]) ? plain[k] : std::ldexp(magnitude, exponent[k] - 100);
  }
}

}  // namespace firn::detail
