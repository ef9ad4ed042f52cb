#pragma once
// Contacts are computed a few at a time, one per "lane" of a short vector of doubles (GCC's
// vector extension: 2 SSE2 or 1 AVX instruction per operation), so the pair loop runs as
// SIMD code on any x86-64 without -march flags. Every lane does the same operations, so a
// contact's result does not depend on which lane or batch it was computed in.
#include <firn/types.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <type_traits>

namespace firn {

/// Lanes of the bond and per-particle loops, and of every loop but the AVX-512 version's
/// contact loops, which take `wide_lanes` (8 doubles, one 512-bit register).
inline constexpr int lanes = 4;
inline constexpr int wide_lanes = 8;

template <int W>
struct LaneVector {
  typedef double type __attribute__((vector_size(W * sizeof(double))));
  typedef std::int64_t mask __attribute__((vector_size(W * sizeof(std::int64_t))));
};
/// W doubles, one per lane, and a comparison's result for them (-1 where true, else 0).
template <int W>
using LaneOf = typename LaneVector<W>::type;
template <int W>
using LaneMaskOf = typename LaneVector<W>::mask;
using Lane = LaneOf<lanes>;
using LaneMask = LaneMaskOf<lanes>;
using Lane2 = LaneOf<2>;  ///< two doubles: the last two of a row of 6 (a force and a torque, a history)
/// The lanes of a lane vector or mask type.
template <class V>
inline constexpr int width_of = static_cast<int>(sizeof(V) / sizeof(double));

#define FIRN_LANE_INLINE __attribute__((always_inline)) inline
#define FIRN_LAMBDA_INLINE __attribute__((always_inline))

// A build for x86-64 without AVX2 (the portable one) also compiles the contact and bond loops
// for AVX2, and for AVX2 with AVX-512's 32 vector registers (still 4-lane, 256-bit vectors: the
// loops' values stay in registers instead of the stack), and picks one at run time. Without FMA:
// every version does the same IEEE operations as the portable one, so results do not depend on
// the CPU, and terms that cancel exactly (a bond bent symmetrically has no shear) still do.
// FIRN_NO_AVX2_DISPATCH turns the dispatch off at build time; at run time the environment
// variable FIRN_NO_AVX512=1 keeps to the AVX2 loops, FIRN_NO_AVX2=1 to the portable ones.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__AVX2__) && !defined(FIRN_NO_AVX2_DISPATCH)
#define FIRN_AVX2_DISPATCH 1
#define FIRN_TARGET_AVX2 __attribute__((target("avx2")))
#define FIRN_TARGET_AVX512 __attribute__((target("avx2,avx512f,avx512vl")))
#else
#define FIRN_AVX2_DISPATCH 0
#endif

/// Which compiled version of the lane loops runs.
enum class LaneCode { portable, avx2, avx512 };

/// The best version the CPU runs, less what FIRN_NO_AVX2 / FIRN_NO_AVX512 rule out (chosen once).
inline LaneCode lane_code() {
#if FIRN_AVX2_DISPATCH
  static const LaneCode code = [] {
    if (!__builtin_cpu_supports("avx2") || std::getenv("FIRN_NO_AVX2")) return LaneCode::portable;
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && !std::getenv("FIRN_NO_AVX512"))
      return LaneCode::avx512;
    return LaneCode::avx2;
  }();
  return code;
#elif defined(__AVX512VL__)  // a build for this CPU (-march=native): one version, the compiler's
  return LaneCode::avx512;
#elif defined(__AVX2__)
  return LaneCode::avx2;
#else
  return LaneCode::portable;
#endif
}

inline const char* lane_code_name(LaneCode code) {
  switch (code) {
    case LaneCode::avx2: return "avx2";
    case LaneCode::avx512: return "avx512";
    default: return "portable";
  }
}

/// The lanes a loop may take, as an argument type: run_lanes hands one to its loop.
template <int W>
using LaneWidth = std::integral_constant<int, W>;

#if FIRN_AVX2_DISPATCH
template <class Loop>
FIRN_TARGET_AVX2 void run_lanes_avx2(const Loop& loop) {
  loop(LaneWidth<lanes>{});
}
template <class Loop>
FIRN_TARGET_AVX512 void run_lanes_avx512(const Loop& loop) {
  loop(LaneWidth<wide_lanes>{});
}
#endif

/// Runs `loop`, an always-inline lambda around a loop over lanes, in the version lane_code()
/// picks: the one place the contact, bond and particle loops are dispatched. The loop gets the
/// widest lanes the version has registers for (LaneWidth<wide_lanes> with AVX-512); a loop
/// written for `lanes` alone ignores it.
template <class Loop>
void run_lanes(const Loop& loop) {
#if FIRN_AVX2_DISPATCH
  switch (lane_code()) {
    case LaneCode::avx512: return run_lanes_avx512(loop);
    case LaneCode::avx2: return run_lanes_avx2(loop);
    default: break;
  }
#endif
#if defined(__AVX512F__)
  loop(LaneWidth<wide_lanes>{});
#else
  loop(LaneWidth<lanes>{});
#endif
}

/// x in every lane.
template <int W = lanes>
FIRN_LANE_INLINE LaneOf<W> lane_splat(double x) {
  return LaneOf<W>{} + x;
}

template <class V>
FIRN_LANE_INLINE V lane_sqrt(V a) {
  V r;
  for (int l = 0; l < width_of<V>; ++l) r[l] = std::sqrt(a[l]);
  return r;
}

template <class V>
FIRN_LANE_INLINE V lane_abs(V a) {
  return a < 0.0 ? -a : a;
}

/// Whether no lane of the mask is set: lets a rare branch (a sliding contact, a turned spring)
/// skip its square root and division for all lanes at once.
template <class M>
FIRN_LANE_INLINE bool none_set(M m) {
  bool any = false;
  for (int l = 0; l < width_of<M>; ++l) any |= m[l] != 0;
  return !any;
}

/// Bit l set where lane l of the mask is set.
template <class M>
FIRN_LANE_INLINE unsigned lane_bits(M m) {
  M weight;
  for (int l = 0; l < width_of<M>; ++l) weight[l] = std::int64_t{1} << l;
  const M b = m & weight;
  std::int64_t bits = 0;
  for (int l = 0; l < width_of<M>; ++l) bits |= b[l];
  return static_cast<unsigned>(bits);
}

/// Flags of 0 or 1, one byte each, as bits (bit l for flag[l]) and back, for `count` <= W
/// flags: a 4-byte load or store per 4 flags and a multiplication that moves every bit to its place.
template <int W = lanes>
FIRN_LANE_INLINE unsigned load_flag_bits(const std::uint8_t* flag, int count) {
  static_assert(std::endian::native == std::endian::little && W % 4 == 0);
  if (count < W) {
    unsigned bits = 0;
    for (int l = 0; l < count; ++l) bits |= unsigned{flag[l]} << l;
    return bits;
  }
  unsigned bits = 0;
  for (int q = 0; q < W; q += 4) {
    std::uint32_t w;
    std::memcpy(&w, flag + q, sizeof w);
    bits |= ((w * 0x01020408u) >> 24) << q;  // byte l's bit lands at 24 + l; every other product bit below 24 or past 31
  }
  return bits;
}
template <int W = lanes>
FIRN_LANE_INLINE void store_flag_bits(std::uint8_t* flag, int count, unsigned bits) {
  if (count < W) {
    for (int l = 0; l < count; ++l) flag[l] = static_cast<std::uint8_t>(bits >> l & 1u);
    return;
  }
  for (int q = 0; q < W; q += 4) {
    const std::uint32_t w = ((bits >> q & 15u) * 0x00204081u) & 0x01010101u;  // bit l lands at 8 l, the copies elsewhere
    std::memcpy(flag + q, &w, sizeof w);
  }
}

/// The set lanes of a `lane_bits` value, in order: lane[0 .. count). The rest repeat 0.
template <int W>
struct LaneSetOf {
  std::uint8_t lane[W];
  int count;
};
template <int W>
inline constexpr std::array<LaneSetOf<W>, (1u << W)> lane_set_table = [] {
  std::array<LaneSetOf<W>, (1u << W)> table{};
  for (unsigned bits = 0; bits < (1u << W); ++bits) {
    LaneSetOf<W>& s = table[bits];
    for (int l = 0; l < W; ++l) s.lane[l] = 0;
    s.count = 0;
    for (int l = 0; l < W; ++l)
      if (bits >> l & 1u) s.lane[s.count++] = static_cast<std::uint8_t>(l);
  }
  return table;
}();
using LaneSet = LaneSetOf<lanes>;
inline constexpr const auto& lane_sets = lane_set_table<lanes>;

/// A 3-vector per lane (structure of arrays).
template <int W>
struct Vec3Of {
  using L = LaneOf<W>;
  L x, y, z;

  FIRN_LANE_INLINE Vec3Of operator+(const Vec3Of& o) const { return {x + o.x, y + o.y, z + o.z}; }
  FIRN_LANE_INLINE Vec3Of operator-(const Vec3Of& o) const { return {x - o.x, y - o.y, z - o.z}; }
  FIRN_LANE_INLINE Vec3Of operator-() const { return {-x, -y, -z}; }
  FIRN_LANE_INLINE Vec3Of& operator+=(const Vec3Of& o) { return *this = *this + o; }
  FIRN_LANE_INLINE Vec3Of& operator-=(const Vec3Of& o) { return *this = *this - o; }
  FIRN_LANE_INLINE Vec3Of& operator*=(L s) { return *this = {x * s, y * s, z * s}; }
  FIRN_LANE_INLINE L dot(const Vec3Of& o) const { return x * o.x + y * o.y + z * o.z; }
  FIRN_LANE_INLINE L squared_norm() const { return dot(*this); }
  FIRN_LANE_INLINE Vec3Of cross(const Vec3Of& o) const {
    return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x};
  }
  /// The vector of lane l.
  FIRN_LANE_INLINE Vec3 at(int l) const { return {x[l], y[l], z[l]}; }
  FIRN_LANE_INLINE void set(int l, const Vec3& v) {
    x[l] = v.x();
    y[l] = v.y();
    z[l] = v.z();
  }

  FIRN_LANE_INLINE friend Vec3Of operator*(L s, const Vec3Of& v) { return {s * v.x, s * v.y, s * v.z}; }
  FIRN_LANE_INLINE friend Vec3Of operator*(double s, const Vec3Of& v) { return {s * v.x, s * v.y, s * v.z}; }
  /// Per lane: where the mask is set a, elsewhere b.
  FIRN_LANE_INLINE friend Vec3Of select(LaneMaskOf<W> m, const Vec3Of& a, const Vec3Of& b) {
    return {m ? a.x : b.x, m ? a.y : b.y, m ? a.z : b.z};
  }
};
using Vec3L = Vec3Of<lanes>;

// Rows: 4 or 6 consecutive doubles of each of 8 lanes (a particle's vector, a contact's
// history or result), moved in or out of the lanes with one 4-double and one 2-double load or
// store per lane and a transpose, instead of single doubles inserted into or taken out of 8-lane
// vectors. Rows l and l + 4 share a register, one in each half, so the shuffles are the 4-lane
// ones done in both halves at once.

/// Four 8-lane vectors (a, b, c, d) as rows: rows[q] holds (a, b, c, d) of lane q in its low
/// half and of lane q + 4 in its high half. A 4 x 4 transpose in each half, so it is its own
/// inverse: load_rows_of_4 takes rows back into lanes with it.
FIRN_LANE_INLINE void rows_of_8(LaneOf<8> a, LaneOf<8> b, LaneOf<8> c, LaneOf<8> d, LaneOf<8> (&rows)[4]) {
  using M8 = LaneMaskOf<8>;
  const LaneOf<8> ab_even = __builtin_shuffle(a, b, M8{0, 8, 2, 10, 4, 12, 6, 14});  // a0 b0 a2 b2 | a4 b4 a6 b6
  const LaneOf<8> ab_odd = __builtin_shuffle(a, b, M8{1, 9, 3, 11, 5, 13, 7, 15});
  const LaneOf<8> cd_even = __builtin_shuffle(c, d, M8{0, 8, 2, 10, 4, 12, 6, 14});
  const LaneOf<8> cd_odd = __builtin_shuffle(c, d, M8{1, 9, 3, 11, 5, 13, 7, 15});
  rows[0] = __builtin_shuffle(ab_even, cd_even, M8{0, 1, 8, 9, 4, 5, 12, 13});  // a0 b0 c0 d0 | a4 b4 c4 d4
  rows[1] = __builtin_shuffle(ab_odd, cd_odd, M8{0, 1, 8, 9, 4, 5, 12, 13});
  rows[2] = __builtin_shuffle(ab_even, cd_even, M8{2, 3, 10, 11, 6, 7, 14, 15});
  rows[3] = __builtin_shuffle(ab_odd, cd_odd, M8{2, 3, 10, 11, 6, 7, 14, 15});
}

/// The 4 x 4 transpose of 4-lane vectors (a, b, c, d): rows[q] = (a, b, c, d) of lane q, or the
/// other way round, lane q of each of 4 rows (it is its own inverse). 8 shuffles.
FIRN_LANE_INLINE void rows_of_4(Lane a, Lane b, Lane c, Lane d, Lane (&rows)[4]) {
  const Lane ab_even = __builtin_shuffle(a, b, LaneMask{0, 4, 2, 6});  // a0 b0 a2 b2
  const Lane ab_odd = __builtin_shuffle(a, b, LaneMask{1, 5, 3, 7});   // a1 b1 a3 b3
  const Lane cd_even = __builtin_shuffle(c, d, LaneMask{0, 4, 2, 6});
  const Lane cd_odd = __builtin_shuffle(c, d, LaneMask{1, 5, 3, 7});
  rows[0] = __builtin_shuffle(ab_even, cd_even, LaneMask{0, 1, 4, 5});  // a0 b0 c0 d0
  rows[1] = __builtin_shuffle(ab_odd, cd_odd, LaneMask{0, 1, 4, 5});
  rows[2] = __builtin_shuffle(ab_even, cd_even, LaneMask{2, 3, 6, 7});
  rows[3] = __builtin_shuffle(ab_odd, cd_odd, LaneMask{2, 3, 6, 7});
}

/// v[c] = the lanes of double c (0-3) of the 8 rows.
FIRN_LANE_INLINE void load_rows_of_4(const double* const* rows, LaneOf<8> (&v)[4]) {
  const auto pair = [&](int l) FIRN_LAMBDA_INLINE {  // rows l and l + 4 in one register
    LaneOf<4> lo, hi;
    std::memcpy(&lo, rows[l], sizeof lo);
    std::memcpy(&hi, rows[l + 4], sizeof hi);
    return LaneOf<8>(__builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7));
  };
  rows_of_8(pair(0), pair(1), pair(2), pair(3), v);
}

/// Lane l's row of rows_of_8's result.
FIRN_LANE_INLINE LaneOf<4> row_of_8(const LaneOf<8> (&rows)[4], int l) {
  return l < 4 ? __builtin_shufflevector(rows[l], rows[l], 0, 1, 2, 3)
               : __builtin_shufflevector(rows[l - 4], rows[l - 4], 4, 5, 6, 7);
}

/// Rows of 6 doubles as two 3-vectors, a (doubles 0-2) and b (3-5), and back.
FIRN_LANE_INLINE void load_rows_of_6(const double* const* rows, Vec3Of<8>& a, Vec3Of<8>& b) {
  using L8 = LaneOf<8>;
  using M8 = LaneMaskOf<8>;
  L8 v[4];
  load_rows_of_4(rows, v);
  const auto tails = [&](int l) FIRN_LAMBDA_INLINE {  // doubles 4-5 of rows l, l + 2, l + 4, l + 6
    Lane2 q[4];
    for (int k = 0; k < 4; ++k) std::memcpy(&q[k], rows[l + 2 * k] + 4, sizeof(Lane2));
    const LaneOf<4> lo = __builtin_shufflevector(q[0], q[1], 0, 1, 2, 3);
    const LaneOf<4> hi = __builtin_shufflevector(q[2], q[3], 0, 1, 2, 3);
    return L8(__builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7));
  };
  const L8 t_even = tails(0), t_odd = tails(1);
  a = {v[0], v[1], v[2]};
  b = {v[3], __builtin_shuffle(t_even, t_odd, M8{0, 8, 2, 10, 4, 12, 6, 14}),
       __builtin_shuffle(t_even, t_odd, M8{1, 9, 3, 11, 5, 13, 7, 15})};
}

FIRN_LANE_INLINE void store_rows_of_6(double* const* rows, const Vec3Of<8>& a, const Vec3Of<8>& b) {
  using L8 = LaneOf<8>;
  using M8 = LaneMaskOf<8>;
  L8 r[4];
  rows_of_8(a.x, a.y, a.z, b.x, r);
#pragma GCC unroll 8
  for (int l = 0; l < 8; ++l) {
    const LaneOf<4> row = row_of_8(r, l);
    std::memcpy(rows[l], &row, sizeof row);
  }
  const L8 t_even = __builtin_shuffle(b.y, b.z, M8{0, 8, 2, 10, 4, 12, 6, 14});  // (y z) of lanes 0 2 4 6
  const L8 t_odd = __builtin_shuffle(b.y, b.z, M8{1, 9, 3, 11, 5, 13, 7, 15});   // and of 1 3 5 7
  const auto store_tails = [&]<int k>() FIRN_LAMBDA_INLINE {  // lanes 2 k and 2 k + 1
    const Lane2 e = __builtin_shufflevector(t_even, t_even, 2 * k, 2 * k + 1);
    const Lane2 o = __builtin_shufflevector(t_odd, t_odd, 2 * k, 2 * k + 1);
    std::memcpy(rows[2 * k] + 4, &e, sizeof e);
    std::memcpy(rows[2 * k + 1] + 4, &o, sizeof o);
  };
  store_tails.template operator()<0>();
  store_tails.template operator()<1>();
  store_tails.template operator()<2>();
  store_tails.template operator()<3>();
}

/// base[index[l]] in each lane l.
template <int W = lanes>
FIRN_LANE_INLINE LaneOf<W> gather_lanes(const double* base, const Index* index) {
  if constexpr (W == 4) {
    return LaneOf<W>{base[index[0]], base[index[1]], base[index[2]], base[index[3]]};
  } else {
    return __builtin_shufflevector(gather_lanes<W / 2>(base, index), gather_lanes<W / 2>(base, index + W / 2), 0,
                                   1, 2, 3, 4, 5, 6, 7);
  }
}

/// base[index[l]] in each lane l: one 4-double load per lane, then a 4 x 4 transpose (rows_of_4,
/// whose fourth row the compiler drops) instead of 12 scalar loads and inserts; 8 lanes as rows (load_rows_of_4). The array
/// must come from a PaddedAllocator (firn/types.hpp): the load at the last element reads 8
/// bytes past it.
template <int W = lanes>
FIRN_LANE_INLINE Vec3Of<W> gather_vec3s(const Vec3* base, const Index* index) {
  static_assert(W == 4 || W == 8, "the gathers are written for 4 and 8 lanes");
  if constexpr (W == 4) {
    Lane a, b, c, d;
    std::memcpy(&a, base[index[0]].data(), sizeof(Lane));
    std::memcpy(&b, base[index[1]].data(), sizeof(Lane));
    std::memcpy(&c, base[index[2]].data(), sizeof(Lane));
    std::memcpy(&d, base[index[3]].data(), sizeof(Lane));
    Lane v[4];
    rows_of_4(a, b, c, d, v);
    return {v[0], v[1], v[2]};
  } else {
    const double* rows[8];
    for (int l = 0; l < 8; ++l) rows[l] = base[index[l]].data();
    LaneOf<8> v[4];
    load_rows_of_4(rows, v);
    return {v[0], v[1], v[2]};
  }
}

/// p[0 .. lanes) in the lanes, and back: for state stored in the order it is computed (bonds).
FIRN_LANE_INLINE Lane load_run(const double* p) {
  Lane v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
FIRN_LANE_INLINE void store_run(double* p, Lane v) { std::memcpy(p, &v, sizeof v); }

/// p[0 .. 4) of an array of Vec3 (12 doubles: 3 loads) transposed into the lanes, and back.
FIRN_LANE_INLINE Vec3L load_vec3_run(const Vec3* p) {
  const double* q = p->data();
  const Lane a = load_run(q), b = load_run(q + 4), c = load_run(q + 8);  // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
  const Lane x = __builtin_shuffle(a, b, LaneMask{0, 3, 6, 6}), y = __builtin_shuffle(a, b, LaneMask{1, 4, 7, 7}),
             z = __builtin_shuffle(a, b, LaneMask{2, 5, 5, 5});
  return {__builtin_shuffle(x, c, LaneMask{0, 1, 2, 5}), __builtin_shuffle(y, c, LaneMask{0, 1, 2, 6}),
          __builtin_shuffle(z, c, LaneMask{0, 1, 4, 7})};
}
FIRN_LANE_INLINE void store_vec3_run(Vec3* p, const Vec3L& v) {
  double* q = p->data();
  const Lane xy = __builtin_shuffle(v.x, v.y, LaneMask{0, 4, 1, 5});  // x0 y0 x1 y1
  const Lane yz = __builtin_shuffle(v.y, v.z, LaneMask{1, 5, 2, 6});  // y1 z1 y2 z2
  const Lane zx = __builtin_shuffle(v.z, v.x, LaneMask{2, 7, 3, 7});  // z2 x3 z3 x3
  store_run(q, __builtin_shuffle(xy, v.z, LaneMask{0, 1, 4, 2}));      // x0 y0 z0 x1
  store_run(q + 4, __builtin_shuffle(yz, v.x, LaneMask{0, 1, 6, 2}));  // y1 z1 x2 y2
  store_run(q + 8, __builtin_shuffle(zx, v.y, LaneMask{0, 1, 7, 2}));  // z2 x3 y3 z3
}

}  // namespace firn
