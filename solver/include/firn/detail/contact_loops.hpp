#pragma once
// The block loops behind KernelContactLaw (firn/contact_law.hpp): a block of pairs or wall
// contacts cut into batches of W lanes, the contact geometry, the kernel inlined per batch, and
// the results scattered to the particles (in rows of 8 with AVX-512). A law's author does not
// call these; they are public only because the kernel is inlined into them in the plugin.
#include <firn/contact.hpp>

namespace firn::detail {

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
    q.load(p, ii, jj, b.periodic);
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
    Vec3Of<W> d = gather_vec3s<W>(x, ii) - gather_vec3s<W>(x, jj);
    if (b.periodic) b.periodic->nearest_image<W>(d);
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

}  // namespace firn::detail
