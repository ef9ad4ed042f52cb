// Parallel bonds (Potyondy & Cundall 2004): an elastic beam of radius Rb between
// two spheres carrying normal and shear force, twisting and bending moment,
// updated incrementally and turned with the bond each step; it breaks, for good,
// when the normal or the shear stress reaches its strength. Formulas: docs/model.md.
#include <firn/contact_models.hpp>
#include <firn/plugin.hpp>

#include <cmath>

namespace {

using namespace firn;

class ParallelBond final : public BondLaw {
 public:
  std::string name() const override { return "parallel_bond"; }

  std::vector<OptionSpec> option_specs() const override {
    return {{"compression_breaks", "boolean", "-", "false",
             "count compressive normal stress toward failure (|Fn|/A, as the paper's code did) instead of "
             "tension only"},
            {"relaxation_time", "number", "s", "0",
             "> 0: the bond's forces and moments relax with this time constant, exp(-dt / T) per step, "
             "before each increment (the paper's code: x 0.995 per 1e-7 s step, T = 2e-5 s); 0: elastic"}};
  }

  void configure(const Options& options) override {
    check_options("bond law parallel_bond", options, option_specs());
    compression_breaks_ = option_bool(options, "compression_breaks", false);
    relaxation_time_ = option_number(options, "relaxation_time", 0.0);
    if (!(relaxation_time_ >= 0.0) || !std::isfinite(relaxation_time_))
      throw Error("bond law parallel_bond: option 'relaxation_time' must be a number >= 0 (s)");
  }

  void bonds(BondBlock& block) const override {
    run_lanes([&](auto) FIRN_LAMBDA_INLINE { bond_loop(block); });  // 4 lanes in every version
  }

 private:

  /// Intact bonds, `lanes` at a time (firn/lanes.hpp).
  FIRN_KERNEL_INLINE void bond_loop(BondBlock& block) const {
    std::size_t batch[lanes];
    int filled = 0;
    std::size_t newly_broken = 0;
    // What the loads keep of themselves over the step (relaxation), computed once: a call to
    // libm inside the batch loop would keep its values on the stack.
    const double keep = relaxation_time_ > 0.0 ? std::exp(-block.dt / relaxation_time_) : 1.0;
    for (std::size_t b = block.begin; b < block.end; ++b) {
      if (block.bonds->broken[b]) continue;
      batch[filled++] = b;
      if (filled == lanes) {
        newly_broken += update_batch(block, batch, lanes, keep);
        filled = 0;
      }
    }
    if (filled > 0) newly_broken += update_batch(block, batch, filled, keep);
    block.newly_broken = newly_broken;
  }

  /// Updates bonds batch[0..count) (lanes past count repeat bond batch[0] and are not stored), the
  /// loads first scaled by `keep`; returns how many broke.
  template <bool libm_trig>
  FIRN_KERNEL_INLINE std::size_t update(BondBlock& block, const std::size_t* batch, int count, double keep) const {
    const ParticleStore& p = *block.particles;
    BondStore& s = *block.bonds;
    const double dt = block.dt;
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
    const Lane rb = row(s.radius), kn = row(s.kn) /* per area, N/m^3 */, ks = row(s.ks);
    const Lane normal_strength = row(s.normal_strength), shear_strength = row(s.shear_strength);
    const Lane damping = row(s.damping);
    Lane fn = row(s.normal_force), twist = row(s.twist_moment);
    Vec3L shear = vec3_row(s.shear_force), bend = vec3_row(s.bend_moment);
    ParticlePairLanes<lanes> q;
    q.load(p, ii, jj);
    const auto [d, vi, vj, wi, wj, ri, rj, mi, mj] = q;  // copies: values, not references into q
    const Lane dist = lane_sqrt(d.squared_norm());
    // Divided, not multiplied by 1 / dist: a bond along an axis then has an exact unit normal, and
    // no shear creeps into pure tension.
    const Vec3L n{d.x / dist, d.y / dist, d.z / dist};
    const Lane gap = ri + rj - dist;  // < 0 in tension
    const Lane ai = ri - 0.5 * gap, aj = rj - 0.5 * gap;
    const Vec3L v = vi - vj - (ai * wi + aj * wj).cross(n);
    const Lane vn = v.dot(n);
    const Vec3L vt = v - vn * n;
    const Vec3L w = wi - wj;  // the full relative rotation rate
    const Lane wn = w.dot(n);
    const Vec3L wb = w - wn * n;

    const Lane area = pi * rb * rb, inertia = 0.25 * pi * rb * rb * rb * rb, polar = 2.0 * inertia;
    if (keep < 1.0) {  // a Maxwell element: the stored loads fade, the increments stay
      fn *= keep;
      shear = keep * shear;
      twist *= keep;
      bend = keep * bend;
    }
    // Incremental update in the bond's current frame.
    fn -= kn * area * vn * dt;
    // The bond also turns about its own axis with the mean spin of its spheres (PFC).
    const Lane spin = 0.5 * (wi + wj).dot(n) * dt;
    Lane cs, sn;
    if (!small_angle_cos_sin<libm_trig>(spin, cs, sn)) return spinning;  // before anything is stored
    turn_into_plane(shear, n);
    shear = cs * shear + sn * n.cross(shear);
    shear -= (ks * area * dt) * vt;
    twist -= ks * polar * wn * dt;
    turn_into_plane(bend, n);
    bend = cs * bend + sn * n.cross(bend);
    bend -= (kn * inertia * dt) * wb;

    const Lane sigma = (compression_breaks_ ? lane_abs(fn) : -fn) / area + lane_sqrt(bend.squared_norm()) * rb / inertia;
    const Lane tau = lane_sqrt(shear.squared_norm()) / area + lane_abs(twist) * rb / polar;
    const Lane normal_ratio = sigma / normal_strength, shear_ratio = tau / shear_strength;
    const Lane stress_ratio = normal_ratio > shear_ratio ? normal_ratio : shear_ratio;
    const LaneMask breaks = (sigma >= normal_strength) | (tau >= shear_strength);

    Vec3L force = fn * n + shear;
    bool any_damping = false;
    for (int l = 0; l < count; ++l) any_damping |= damping[l] > 0.0;
    if (any_damping) {
      // Viscous damping as a fraction of critical for the bond springs, m* the pair's reduced mass.
      const Lane m = mi * mj / (mi + mj);
      force -= (2.0 * damping) * (lane_sqrt(kn * area * m) * vn * n + lane_sqrt(ks * area * m) * vt);
    }
    const Vec3L moment = twist * n + bend;
    const Vec3L nxf = n.cross(force);
    const Vec3L torque_i = -ai * nxf + moment, torque_j = -aj * nxf - moment;

    std::size_t broke = 0;
    if (in_a_row) {
      store_run(&s.normal_force[b0], fn);
      store_vec3_run(&s.shear_force[b0], shear);
      store_run(&s.twist_moment[b0], twist);
      store_vec3_run(&s.bend_moment[b0], bend);
      store_run(&s.stress_ratio[b0], stress_ratio);
    } else {
      for (int l = 0; l < count; ++l) {
        const std::size_t b = batch[l];
        s.normal_force[b] = fn[l];
        s.shear_force[b] = shear.at(l);
        s.twist_moment[b] = twist[l];
        s.bend_moment[b] = bend.at(l);
        s.stress_ratio[b] = stress_ratio[l];
      }
    }
    for (int l = 0; l < count; ++l) {
      const std::size_t b = batch[l];
      if (breaks[l]) {  // a broken bond carries nothing from this step on
        s.broken[b] = 1;
        s.break_time[b] = block.time;
        ++broke;
        block.on_second[block.second_slot[b]] = ForceOnParticle{Vec3::Zero(), Vec3::Zero()};
        continue;
      }
      block.force_first[ii[l]] += force.at(l);
      block.torque_first[ii[l]] += torque_i.at(l);
      block.on_second[block.second_slot[b]] = ForceOnParticle{-force.at(l), torque_j.at(l)};
    }
    return broke;
  }

  /// cos and sin of the bond's spin in one step: a few 1e-4 rad, where their Taylor series to
  /// the 5th order is exact to rounding (error below 1e-20 under 1e-3 rad); libm past that.
  /// Returns false, c and s unset, where a lane's angle is past that and `libm` is false.
  template <bool libm>
  FIRN_KERNEL_INLINE static bool small_angle_cos_sin(Lane a, Lane& c, Lane& s) {
    const LaneMask large = ~(lane_abs(a) < 1e-3);  // NaN too
    if constexpr (!libm) {
      if (!none_set(large)) return false;
    }
    const Lane a2 = a * a;
    c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0));
    s = a * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)));
    if constexpr (libm) {
      for (int l = 0; l < lanes; ++l)
        if (large[l]) {
          c[l] = std::cos(a[l]);
          s[l] = std::sin(a[l]);
        }
    }
    return true;
  }

  /// A batch with a bond spinning by more than 1e-3 rad in a step (rare): update<true>, out of
  /// line, so that the usual batch loop calls no libm function and keeps its values in registers
  /// (a call clobbers every vector register). Portable code, the same IEEE operations.
  __attribute__((noinline)) std::size_t update_spinning(BondBlock& block, const std::size_t* batch, int count,
                                                        double keep) const {
    return update<true>(block, batch, count, keep);
  }

  /// update<false>, or update_spinning where a bond of the batch spins too fast for it.
  FIRN_KERNEL_INLINE std::size_t update_batch(BondBlock& block, const std::size_t* batch, int count,
                                              double keep) const {
    const std::size_t broke = update<false>(block, batch, count, keep);
    return broke != spinning ? broke : update_spinning(block, batch, count, keep);
  }
  static constexpr std::size_t spinning = ~std::size_t{0};  ///< update<false>: nothing done, see update_spinning

  bool compression_breaks_ = false;
  double relaxation_time_ = 0.0;
};

}  // namespace

FIRN_BOND_PLUGIN(ParallelBond, "parallel_bond",
                 "Potyondy-Cundall parallel bonds: normal/shear force, twisting/bending moment, brittle failure")
