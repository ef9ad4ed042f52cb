#pragma once
// Contact laws. A law is a plugin; the solver hands it whole blocks of contacts
// so that dispatch is virtual once per block. The per-contact maths is a small
// "kernel" struct that the templates below inline into the block loops.
#include <firn/lanes.hpp>
#include <firn/material.hpp>
#include <firn/options.hpp>
#include <firn/particles.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

/// Kernel call operators are forced inline into the block loops: the compiler
/// otherwise keeps them out of line, a call per contact (measured: about half the pair time).
#define FIRN_KERNEL_INLINE __attribute__((always_inline)) inline

namespace firn {

/// Up to W contacts as a law sees them (one per lane; W is `lanes` or `wide_lanes`, see
/// run_lanes): geometry and kinematics in the world frame. Lanes past the block's end repeat
/// lane 0 with a scratch history; their results are dropped.
template <int W>
struct ContactLanes {
  Vec3Of<W> normal;            ///< unit normal, pointing from the other body toward particle i
  LaneOf<W> overlap;           ///< m, > 0
  LaneOf<W> radius_eff;        ///< R* = Ri Rj / (Ri + Rj), or Ri against a wall
  LaneOf<W> mass_eff;          ///< m* = mi mj / (mi + mj), or mi against a wall
  Vec3Of<W> velocity;          ///< velocity of i's material point at the contact relative to the other body's
  Vec3Of<W> angular_velocity;  ///< wi - wj (rolling); wi against a wall
  Index pair[W];               ///< index into the material pair table
  double* history[W];          ///< the law's history_size() doubles of each contact, zero for a new one
};

/// What the law returns for its contacts: acting on particle i.
template <int W>
struct ResultLanes {
  Vec3Of<W> force{};           ///< total contact force on i
  Vec3Of<W> rolling_torque{};  ///< torque on i besides the lever-arm torque of `force`
};

/// Reads 3 doubles at `offset` of every lane's history.
template <int W>
FIRN_LANE_INLINE Vec3Of<W> load_history(double* const* history, int offset) {
  Vec3Of<W> v;
  for (int l = 0; l < W; ++l) {
    v.x[l] = history[l][offset];
    v.y[l] = history[l][offset + 1];
    v.z[l] = history[l][offset + 2];
  }
  return v;
}

template <int W>
FIRN_LANE_INLINE void store_history(double* const* history, int offset, const Vec3Of<W>& v) {
  for (int l = 0; l < W; ++l) {
    history[l][offset] = v.x[l];
    history[l][offset + 1] = v.y[l];
    history[l][offset + 2] = v.z[l];
  }
}

/// The 6 doubles of every lane's history as two 3-vectors, a (doubles 0-2) and b (3-5), and back.
template <int W>
FIRN_LANE_INLINE void load_history_pair(double* const* history, Vec3Of<W>& a, Vec3Of<W>& b) {
  if constexpr (W == 8) {
    load_rows_of_6(history, a, b);
  } else {
    a = load_history<W>(history, 0);
    b = load_history<W>(history, 3);
  }
}

template <int W>
FIRN_LANE_INLINE void store_history_pair(double* const* history, const Vec3Of<W>& a, const Vec3Of<W>& b) {
  if constexpr (W == 8) {
    store_rows_of_6(history, a, b);
  } else {
    store_history(history, 0, a);
    store_history(history, 3, b);
  }
}

/// The rows of a per-material-pair coefficient table for the lanes' pairs; `rows(&T::field)`
/// gathers one coefficient. With one material (a table of one row) it is broadcast instead.
template <class T, int W>
struct LaneRows {
  const T* row[W];
  bool one_row;
  LaneRows(const std::vector<T>& table, const Index* pair) : one_row(table.size() == 1) {
    for (int l = 0; l < W; ++l) row[l] = &table[one_row ? 0 : static_cast<std::size_t>(pair[l])];
  }
  FIRN_LANE_INLINE LaneOf<W> operator()(double T::*field) const {
    if (one_row) return lane_splat<W>(row[0]->*field);
    LaneOf<W> v;
    for (int l = 0; l < W; ++l) v[l] = row[l]->*field;
    return v;
  }
};

/// The two particles i and j of W pairs (contacts or bonds), gathered from the store.
template <int W = lanes>
struct ParticlePairLanes {
  Vec3Of<W> d{};  ///< xi - xj
  Vec3Of<W> vi{}, vj{}, wi{}, wj{};
  LaneOf<W> ri{}, rj{}, mi{}, mj{};

  FIRN_LANE_INLINE void load(const ParticleStore& p, const Index* i, const Index* j) {
    d = gather_vec3s<W>(p.position.data(), i) - gather_vec3s<W>(p.position.data(), j);
    vi = gather_vec3s<W>(p.velocity.data(), i);
    vj = gather_vec3s<W>(p.velocity.data(), j);
    wi = gather_vec3s<W>(p.angular_velocity.data(), i);
    wj = gather_vec3s<W>(p.angular_velocity.data(), j);
    ri = gather_lanes<W>(p.radius.data(), i);
    rj = gather_lanes<W>(p.radius.data(), j);
    mi = gather_lanes<W>(p.mass.data(), i);
    mj = gather_lanes<W>(p.mass.data(), j);
  }
};

/// What the solver gets back for one wall or tool contact: acting on particle i.
struct ContactResult {
  Vec3 force = Vec3::Zero();           ///< total contact force on i
  Vec3 rolling_torque = Vec3::Zero();  ///< torque on i, the lever-arm torque of `force` included
};

/// A block of particle-particle pairs from the neighbour list (half list: i < j once, sorted
/// by i). For each touching pair the law adds what it gives particle i to force_first[i] and
/// torque_first[i] (the block holds all of i's pairs, in order, so the sum does not depend on
/// the threads), writes what it gives j at on_second[second_slot[k]], and zeroes that entry
/// when the pair separates (the block loop below does all this for every law): the solver
/// then sums each particle's entries without looking at which pairs touch. in_contact[k]
/// says whether pair k touched at the last step.
struct PairBlock {
  const ParticleStore* particles;
  const Index* first;     ///< particle i of each pair
  const Index* second;    ///< particle j of each pair
  std::size_t count;
  double* history;        ///< history_size() doubles per pair, zero for a new contact
  std::uint8_t* in_contact;  ///< per pair: touching at the last step (its history may be non-zero)
  Vec3* force_first;              ///< per particle (all of them): the law adds the force on i
  Vec3* torque_first;             ///< per particle: the law adds the torque on i
  ForceOnParticle* on_second;     ///< the whole list's entries on particles j, at second_slot[k]
  const std::size_t* second_slot;  ///< per pair of the block
  double dt;
  std::size_t touching = 0;  ///< out: pairs in contact in this block
};

/// One contact of a particle with a wall or a tool, geometry computed by the solver.
struct WallContact {
  Index particle;
  Vec3 normal;          ///< unit, from the wall toward the particle centre
  double overlap;
  Vec3 wall_velocity;   ///< velocity of the wall surface at the contact point
  Index pair;
  double* history;
};

/// A block of wall contacts; the law writes one result per contact, the solver applies them.
struct WallBlock {
  const ParticleStore* particles;
  const WallContact* contacts;
  std::size_t count;
  ContactResult* results;
  double dt;
};

class ContactLaw {
 public:
  virtual ~ContactLaw() = default;
  virtual std::string name() const = 0;
  /// Doubles of per-contact history (tangential spring, rolling spring, ...).
  virtual int history_size() const = 0;
  /// Rewrites one pair's history for the same contact seen from its other particle: a re-sort
  /// can make a pair's second particle its first (LAMMPS GRANULAR's history transfer factors).
  virtual void reverse_history(double* history) const = 0;
  /// The options this law accepts; used by configure() and the documentation.
  virtual std::vector<OptionSpec> option_specs() const = 0;
  /// Reads scene options; throws firn::Error on an unknown key or bad value.
  virtual void configure(const Options& options) = 0;
  /// Precomputes per-material-pair coefficients; called before the first step.
  virtual void prepare(const MaterialTable& materials) = 0;
  virtual void particle_pairs(PairBlock& block) const = 0;
  virtual void wall_contacts(WallBlock& block) const = 0;
  /// Duration of a head-on impact at `speed` for the pair (s); the time step must resolve it.
  virtual double contact_duration(Index pair, double radius_eff, double mass_eff, double speed) const = 0;
};

// ---------------------------------------------------------------------------
// Block loops shared by every law. `Kernel` provides
//   static constexpr int history_size;
//   static void reverse_history(double* history);  // optional: by default each double changes
//                                                  // sign, as springs between the particles do
//   bool rolling() const;   // false: angular velocity and rolling torque are skipped
//   Index material_count() const;
//   template <int W>
//   FIRN_KERNEL_INLINE void operator()(const ContactLanes<W>&, double dt, ResultLanes<W>&) const;
// and is called for W contacts at a time (W: what run_lanes hands the loop).

/// What pair_block_loop does with a full batch of 8 results, as its lane-by-lane loop does it:
/// adds force and torque_i to particle i's, stores (-force, torque_j) as the entry on j. The
/// results go through rows_of_8, so each lane's 3-vectors are halves of registers, not single
/// doubles taken out of 8-lane vectors.
FIRN_LANE_INLINE void scatter_rows_of_8(PairBlock& b, const std::size_t* batch, const Index* ii, const Vec3Of<8>& force,
                                        const Vec3Of<8>& torque_i, const Vec3Of<8>& torque_j) {
  static_assert(sizeof(ForceOnParticle) == 6 * sizeof(double), "an entry is 6 doubles: force, then torque");
  using L8 = LaneOf<8>;
  L8 f[4], t[4], j[4];
  rows_of_8(force.x, force.y, force.z, torque_j.y, f);  // (fx fy fz tjy)
  rows_of_8(torque_i.x, torque_i.y, torque_i.z, torque_j.z, t);  // (tix tiy tiz tjz)
  rows_of_8(-force.x, -force.y, -force.z, torque_j.x, j);  // (-fx -fy -fz tjx): the first 4 doubles of j's entry
  const auto add_to = [](Vec3& v, Lane row) FIRN_LAMBDA_INLINE {  // v += (row[0], row[1], row[2])
    Lane2 xy;
    std::memcpy(&xy, v.data(), sizeof xy);
    xy += __builtin_shufflevector(row, row, 0, 1);
    std::memcpy(v.data(), &xy, sizeof xy);
    v.z() += row[2];
  };
  // Locals, not b's members: the stores below could alias b, which would reload them each time.
  Vec3* const force_first = b.force_first;
  Vec3* const torque_first = b.torque_first;
  ForceOnParticle* const on_second = b.on_second;
  const std::size_t* const second_slot = b.second_slot;
#pragma GCC unroll 8  // so that the rows stay in registers
  for (int l = 0; l < 8; ++l) {
    const Lane fl = row_of_8(f, l), tl = row_of_8(t, l);
    add_to(force_first[ii[l]], fl);
    add_to(torque_first[ii[l]], tl);
    double* entry = on_second[second_slot[batch[l]]].force.data();
    const Lane first4 = row_of_8(j, l);
    const Lane2 last2{fl[3], tl[3]};
    std::memcpy(entry, &first4, sizeof first4);
    std::memcpy(entry + 4, &last2, sizeof last2);
  }
}

template <int W, class Kernel>
FIRN_KERNEL_INLINE void pair_block_loop(const Kernel& kernel, PairBlock& b) {
  using L = LaneOf<W>;
  const ParticleStore& p = *b.particles;
  const Vec3* x = p.position.data();
  const double* r = p.radius.data();
  const Index* mat = p.material.data();
  const Index nmat_stride = kernel.material_count();
  constexpr int hs = Kernel::history_size;
  constexpr std::size_t prefetch_ahead = 64;
  double scratch[W * (hs > 0 ? hs : 1)] = {};  // the history of lanes past the end
  std::size_t batch[2 * W];  // the touching pairs not yet computed, room for one more test
  int filled = 0;
  std::size_t touching = 0;

  const auto compute = [&](int n) FIRN_LAMBDA_INLINE {
    ContactLanes<W> c{};
    Index ii[W], jj[W];
    for (int l = 0; l < W; ++l) {
      const std::size_t k = batch[l < n ? l : 0];
      ii[l] = b.first[k];
      jj[l] = b.second[k];
      c.pair[l] = nmat_stride == 1 ? 0 : mat[ii[l]] * nmat_stride + mat[jj[l]];
      c.history[l] = l < n ? b.history + k * hs : scratch + l * hs;
    }
    ParticlePairLanes<W> q;
    q.load(p, ii, jj);
    const auto& [d, vi, vj, wi, wj, ri, rj, mi, mj] = q;
    const L rsum = ri + rj;
    const L dist2 = d.squared_norm();
    const L inv_dist = 1.0 / lane_sqrt(dist2);
    c.normal = inv_dist * d;
    c.overlap = rsum - dist2 * inv_dist;
    const L ai = ri - 0.5 * c.overlap, aj = rj - 0.5 * c.overlap;
    // R* = ri rj / (ri + rj) and m* = mi mj / (mi + mj) with one division.
    const L msum = mi + mj;
    const L inv = 1.0 / (rsum * msum);
    c.radius_eff = ri * rj * msum * inv;
    c.mass_eff = mi * mj * rsum * inv;
    c.velocity = vi - vj - (ai * wi + aj * wj).cross(c.normal);
    if (kernel.rolling()) c.angular_velocity = wi - wj;
    ResultLanes<W> res;
    kernel(c, b.dt, res);
    const Vec3Of<W> nxf = c.normal.cross(res.force);
    const Vec3Of<W> torque_i = -ai * nxf + res.rolling_torque;
    const Vec3Of<W> torque_j = -aj * nxf - res.rolling_torque;
    if constexpr (W == 8) {
      if (n == W) {  // a full batch: the results transposed into rows, not taken lane by lane
        scatter_rows_of_8(b, batch, ii, res.force, torque_i, torque_j);
        return;
      }
    }
    for (int l = 0; l < n; ++l) {
      const std::size_t k = batch[l];
      b.force_first[ii[l]] += res.force.at(l);
      b.torque_first[ii[l]] += torque_i.at(l);
      b.on_second[b.second_slot[k]] = ForceOnParticle{-res.force.at(l), torque_j.at(l)};
    }
  };

  // The listed pairs are tested W at a time (lanes past the end repeat the block's first
  // pair), so a pair gets the same arithmetic wherever the threads' blocks start. Whether a pair
  // touches is a coin toss: the touching ones are appended to the batch without a branch (a
  // table gives the set lanes of each mask), and only a pair that just separated is handled alone.
  for (std::size_t base = 0; base < b.count; base += W) {
    const int listed = static_cast<int>(std::min<std::size_t>(W, b.count - base));
    // The second particles' vectors, some way ahead: a particle j of another thread's chunks was
    // moved there since this thread last read it, and costs a transfer between cores.
    if (base + prefetch_ahead + W <= b.count) {
      for (int l = 0; l < W; ++l) {
        const Index j = b.second[base + prefetch_ahead + l];
        __builtin_prefetch(&x[j]);
        __builtin_prefetch(&p.velocity[j]);
        __builtin_prefetch(&p.angular_velocity[j]);
      }
    }
    Index ii[W], jj[W];
    for (int l = 0; l < W; ++l) {
      const std::size_t k = l < listed ? base + l : 0;
      ii[l] = b.first[k];
      jj[l] = b.second[k];
    }
    const Vec3Of<W> d = gather_vec3s<W>(x, ii) - gather_vec3s<W>(x, jj);
    const L rsum = gather_lanes<W>(r, ii) + gather_lanes<W>(r, jj);
    const unsigned listed_bits = (1u << listed) - 1;
    const unsigned touches = ~lane_bits(d.squared_norm() >= rsum * rsum) & listed_bits;  // NaN: touches
    std::uint8_t* in_contact = b.in_contact + base;
    const unsigned touched = load_flag_bits<W>(in_contact, listed);  // at the last step
    for (unsigned separated = touched & ~touches; separated != 0; separated &= separated - 1) {
      // Just separated: the pair forgets its history and its force on j.
      const std::size_t k = base + static_cast<std::size_t>(__builtin_ctz(separated));
      double* h = b.history + k * hs;
      for (int q = 0; q < hs; ++q) h[q] = 0.0;
      b.on_second[b.second_slot[k]] = ForceOnParticle{Vec3::Zero(), Vec3::Zero()};
    }
    store_flag_bits<W>(in_contact, listed, touches);
    const LaneSetOf<W>& set = lane_set_table<W>[touches];
    for (int l = 0; l < W; ++l) batch[filled + l] = base + set.lane[l];
    filled += set.count;
    touching += static_cast<std::size_t>(set.count);
    if (filled >= W) {
      compute(W);
      filled -= W;
      for (int l = 0; l < W; ++l) batch[l] = batch[W + l];  // the first `filled` matter
    }
  }
  if (filled > 0) compute(filled);
  b.touching = touching;
}

/// wall_block_loop's lanes for 8 wall contacts (v: the particles' velocities): all but the
/// history pointers.
FIRN_LANE_INLINE void wall_batch_of_8(const ParticleStore& p, const WallContact* wc, ContactLanes<8>& c,
                                      Vec3Of<8>& v, Vec3Of<8>& wall_velocity) {
  static_assert(offsetof(WallContact, overlap) == offsetof(WallContact, normal) + 3 * sizeof(double),
                "the normal and the overlap are loaded as one row of 4 doubles");
  static_assert(offsetof(WallContact, pair) >= offsetof(WallContact, wall_velocity) + 3 * sizeof(double) &&
                    sizeof(WallContact) >= offsetof(WallContact, wall_velocity) + 4 * sizeof(double),
                "the wall velocity is loaded as a row of 4 doubles, the 4th not used");
  Index ii[8];
  const double* normal_rows[8];
  const double* velocity_rows[8];
  for (int l = 0; l < 8; ++l) {
    ii[l] = wc[l].particle;
    c.pair[l] = wc[l].pair;
    normal_rows[l] = wc[l].normal.data();
    velocity_rows[l] = wc[l].wall_velocity.data();
  }
  LaneOf<8> r[4];
  load_rows_of_4(normal_rows, r);
  c.normal = {r[0], r[1], r[2]};
  c.overlap = r[3];
  load_rows_of_4(velocity_rows, r);
  wall_velocity = {r[0], r[1], r[2]};
  c.radius_eff = gather_lanes<8>(p.radius.data(), ii);
  c.mass_eff = gather_lanes<8>(p.mass.data(), ii);
  v = gather_vec3s<8>(p.velocity.data(), ii);
  c.angular_velocity = gather_vec3s<8>(p.angular_velocity.data(), ii);
}

template <int W, class Kernel>
FIRN_KERNEL_INLINE void wall_block_loop(const Kernel& kernel, WallBlock& b) {
  const ParticleStore& p = *b.particles;
  constexpr int hs = Kernel::history_size;
  double scratch[W * (hs > 0 ? hs : 1)] = {};
  for (std::size_t base = 0; base < b.count; base += W) {
    const int n = static_cast<int>(std::min<std::size_t>(W, b.count - base));
    // A full batch of 8 moves its vectors as rows; otherwise lane by lane.
    bool rows = false;
    if constexpr (W == 8) rows = n == W;
    ContactLanes<W> c{};
    Vec3Of<W> v{}, wall_velocity{};
    if constexpr (W == 8) {
      if (rows) {
        wall_batch_of_8(p, b.contacts + base, c, v, wall_velocity);
        for (int l = 0; l < W; ++l) c.history[l] = b.contacts[base + l].history;
      }
    }
    if (!rows) {
      for (int l = 0; l < W; ++l) {
        const WallContact& wc = b.contacts[base + (l < n ? l : 0)];
        const Index i = wc.particle;
        c.normal.set(l, wc.normal);
        c.overlap[l] = wc.overlap;
        c.radius_eff[l] = p.radius[i];
        c.mass_eff[l] = p.mass[i];
        v.set(l, p.velocity[i]);
        c.angular_velocity.set(l, p.angular_velocity[i]);
        wall_velocity.set(l, wc.wall_velocity);
        c.pair[l] = wc.pair;
        c.history[l] = l < n ? wc.history : scratch + l * hs;
      }
    }
    const LaneOf<W> a = c.radius_eff - c.overlap;  // lever arm: the contact point's distance from the centre
    c.velocity = v - (a * c.angular_velocity).cross(c.normal) - wall_velocity;
    ResultLanes<W> res;
    kernel(c, b.dt, res);
    // The lever-arm torque is folded in here so the solver only adds results.
    const Vec3Of<W> torque = res.rolling_torque - a * c.normal.cross(res.force);
    if constexpr (W == 8) {
      if (rows) {
        double* out[8];
        for (int l = 0; l < W; ++l) out[l] = b.results[base + l].force.data();
        store_rows_of_6(out, res.force, torque);
        continue;
      }
    }
    for (int l = 0; l < n; ++l) b.results[base + l] = ContactResult{res.force.at(l), torque.at(l)};
  }
}

/// Implements the virtual block interface for a kernel type; a plugin derives from this.
template <class Kernel>
class KernelContactLaw : public ContactLaw {
 public:
  int history_size() const override { return Kernel::history_size; }
  void reverse_history(double* history) const override {
    if constexpr (requires { Kernel::reverse_history(history); })
      Kernel::reverse_history(history);
    else
      for (int k = 0; k < Kernel::history_size; ++k) history[k] = -history[k];
  }
  void particle_pairs(PairBlock& block) const override {
    run_lanes([&](auto width) FIRN_LAMBDA_INLINE { pair_block_loop<decltype(width)::value>(kernel_, block); });
  }
  void wall_contacts(WallBlock& block) const override {
    run_lanes([&](auto width) FIRN_LAMBDA_INLINE { wall_block_loop<decltype(width)::value>(kernel_, block); });
  }

 protected:
  Kernel kernel_;
};

}  // namespace firn
