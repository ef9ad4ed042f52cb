#pragma once
// The block loop behind KernelBondLaw (firn/bond_law.hpp): the intact bonds of a block in
// batches of `lanes`, their state loaded as vectors where a batch is a run of the store, the
// spheres gathered, the kernel inlined, the loads stored and the forces scattered. A bond law's
// author does not call these; they are public only because the kernel is inlined into them.
#include <firn/bond.hpp>
#include <firn/contact.hpp>

#include <cstddef>
#include <type_traits>

namespace firn::detail {

/// bond_batch's answer when the kernel asked for its exact path: nothing was stored.
inline constexpr std::size_t bond_batch_needs_exact = ~std::size_t{0};

/// Updates bonds batch[0..count) (lanes past count repeat bond batch[0] and are not stored);
/// returns how many broke, or bond_batch_needs_exact.
template <class Exact, class Kernel, class Constants>
FIRN_KERNEL_INLINE std::size_t bond_batch(const Kernel& kernel, const Constants& constants, BondBlock& block,
                                          const std::size_t* batch, int count) {
  const ParticleStore& p = *block.particles;
  BondStore& s = *block.bonds;
  Index ii[lanes], jj[lanes];
  // The usual batch: `lanes` intact bonds in a row, whose state is loaded and stored as vectors.
  const std::size_t b0 = batch[0];
  const bool in_a_row = count == lanes && batch[lanes - 1] == b0 + lanes - 1;
  std::size_t bb[lanes];
  for (int l = 0; l < lanes; ++l) {
    bb[l] = batch[l < count ? l : 0];
    ii[l] = s.first[bb[l]];
    jj[l] = s.second[bb[l]];
  }
  // Each value built whole (not lane by lane), so that it can stay in a register.
  const auto row = [&](const std::vector<double>& v) FIRN_LAMBDA_INLINE {
    return in_a_row ? load_run(&v[b0]) : Lane{v[bb[0]], v[bb[1]], v[bb[2]], v[bb[3]]};
  };
  const auto vec3_row = [&](const std::vector<Vec3>& v) FIRN_LAMBDA_INLINE {
    if (in_a_row) return load_vec3_run(&v[b0]);
    const Vec3 &a = v[bb[0]], &b = v[bb[1]], &c = v[bb[2]], &d = v[bb[3]];
    return Vec3L{Lane{a.x(), b.x(), c.x(), d.x()}, Lane{a.y(), b.y(), c.y(), d.y()},
                 Lane{a.z(), b.z(), c.z(), d.z()}};
  };
  BondLanes b{};
  b.count = count;
  b.radius = row(s.radius);
  b.kn = row(s.kn);
  b.ks = row(s.ks);
  b.normal_strength = row(s.normal_strength);
  b.shear_strength = row(s.shear_strength);
  b.damping = row(s.damping);
  b.normal_force = row(s.normal_force);
  b.twist_moment = row(s.twist_moment);
  b.shear_force = vec3_row(s.shear_force);
  b.bend_moment = vec3_row(s.bend_moment);
  ParticlePairLanes<lanes> q;
  q.load(p, ii, jj, block.periodic);
  const auto [d, vi, vj, wi, wj, ri, rj, mi, mj] = q;  // copies: values, not references into q
  const Lane dist = lane_sqrt(d.squared_norm());
  // Divided, not multiplied by 1 / dist: a bond along an axis then has an exact unit normal, and
  // no shear creeps into pure tension.
  const Vec3L n{d.x / dist, d.y / dist, d.z / dist};
  const Lane gap = ri + rj - dist;
  const Lane ai = ri - 0.5 * gap, aj = rj - 0.5 * gap;
  const Vec3L v = vi - vj - (ai * wi + aj * wj).cross(n);
  const Lane vn = v.dot(n);
  const Vec3L w = wi - wj;  // the full relative rotation rate
  const Lane wn = w.dot(n);
  b.normal = n;
  b.gap = gap;
  b.lever_i = ai;
  b.lever_j = aj;
  b.normal_velocity = vn;
  b.tangential_velocity = v - vn * n;
  b.twist_rate = wn;
  b.bend_rate = w - wn * n;
  b.axial_spin = 0.5 * (wi + wj).dot(n);
  b.mass_i = mi;
  b.mass_j = mj;
  BondResultLanes out;
  if (!kernel(b, constants, out, Exact{})) return bond_batch_needs_exact;  // before anything is stored
  const Vec3L nxf = n.cross(out.force);
  const Vec3L torque_i = -ai * nxf + out.moment, torque_j = -aj * nxf - out.moment;

  std::size_t broke = 0;
  if (in_a_row) {
    store_run(&s.normal_force[b0], b.normal_force);
    store_vec3_run(&s.shear_force[b0], b.shear_force);
    store_run(&s.twist_moment[b0], b.twist_moment);
    store_vec3_run(&s.bend_moment[b0], b.bend_moment);
    store_run(&s.stress_ratio[b0], out.stress_ratio);
  } else {
    for (int l = 0; l < count; ++l) {
      const std::size_t k = batch[l];
      s.normal_force[k] = b.normal_force[l];
      s.shear_force[k] = b.shear_force.at(l);
      s.twist_moment[k] = b.twist_moment[l];
      s.bend_moment[k] = b.bend_moment.at(l);
      s.stress_ratio[k] = out.stress_ratio[l];
    }
  }
  for (int l = 0; l < count; ++l) {
    const std::size_t k = batch[l];
    if (out.breaks[l]) {  // a broken bond carries nothing from this step on
      s.broken[k] = 1;
      s.break_time[k] = block.time;
      ++broke;
      block.on_second[block.second_slot[k]] = ForceOnParticle{Vec3::Zero(), Vec3::Zero()};
      continue;
    }
    block.force_first[ii[l]] += out.force.at(l);
    block.torque_first[ii[l]] += torque_i.at(l);
    block.on_second[block.second_slot[k]] = ForceOnParticle{-out.force.at(l), torque_j.at(l)};
  }
  return broke;
}

/// The batch on the kernel's exact path, out of line, so that the usual batch loop calls no
/// function (a call clobbers every vector register). Portable code, the same IEEE operations.
template <class Kernel, class Constants>
__attribute__((noinline)) std::size_t bond_batch_exact(const Kernel& kernel, const Constants& constants,
                                                       BondBlock& block, const std::size_t* batch, int count) {
  return bond_batch<std::true_type>(kernel, constants, block, batch, count);
}

template <class Kernel, class Constants>
FIRN_KERNEL_INLINE std::size_t bond_batch_either(const Kernel& kernel, const Constants& constants, BondBlock& block,
                                                 const std::size_t* batch, int count) {
  const std::size_t broke = bond_batch<std::false_type>(kernel, constants, block, batch, count);
  return broke != bond_batch_needs_exact ? broke : bond_batch_exact(kernel, constants, block, batch, count);
}

/// The intact bonds of the block, `lanes` at a time (firn/lanes.hpp).
template <class Kernel>
FIRN_KERNEL_INLINE void bond_block_loop(const Kernel& kernel, BondBlock& block) {
  std::size_t batch[lanes];
  int filled = 0;
  std::size_t newly_broken = 0;
  const auto constants = kernel.block_constants(block);
  for (std::size_t k = block.begin; k < block.end; ++k) {
    if (block.bonds->broken[k]) continue;
    batch[filled++] = k;
    if (filled == lanes) {
      newly_broken += bond_batch_either(kernel, constants, block, batch, lanes);
      filled = 0;
    }
  }
  if (filled > 0) newly_broken += bond_batch_either(kernel, constants, block, batch, filled);
  block.newly_broken = newly_broken;
}

}  // namespace firn::detail
