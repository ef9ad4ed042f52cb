// Parallel bonds (Potyondy & Cundall 2004): an elastic beam of radius Rb between
// two spheres carrying normal and shear force, twisting and bending moment,
// updated incrementally and turned with the bond each step; it breaks, for good,
// when the normal or the shear stress reaches its strength. Formulas: docs/model.md.
#include <firn/contact_models.hpp>
#include <firn/plugin.hpp>

#include <cmath>
#include <cstring>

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
    run_lanes([&]() FIRN_LAMBDA_INLINE { bond_loop(block); });
  }

 private:

  /// Intact bonds, `lanes` at a time (firn/lanes.hpp).
  FIRN_KERNEL_INLINE void bond_loop(BondBlock& block) const {
    std::size_t batch[lanes];
    int filled = 0;
    std::size_t newly_broken = 0;
    for (std::size_t b = block.begin; b < block.end; ++b) {
      if (block.bonds->broken[b]) continue;
      batch[filled++] = b;
      if (filled == lanes) {
        newly_broken += update(block, batch, lanes);
        filled = 0;
      }
    }
    if (filled > 0) newly_broken += update(block, batch, filled);
    block.newly_broken = newly_broken;
  }

  /// Updates bonds batch[0..count) (lanes past count repeat bond batch[0] and are not stored);
  /// returns how many broke.
  FIRN_KERNEL_INLINE std::size_t update(BondBlock& block, const std::size_t* batch, int count) const {
    const ParticleStore& p = *block.particles;
    BondStore& s = *block.bonds;
    const double dt = block.dt;
    ParticlePairLanes q;
    Vec3L shear{}, bend{};
    Lane rb{}, kn{}, ks{}, normal_strength{}, shear_strength{}, damping{}, fn{}, twist{};
    Index ii[lanes], jj[lanes];
    // The usual batch: `lanes` intact bonds in a row, whose state is loaded and stored as vectors.
    const std::size_t b0 = batch[0];
    const bool in_a_row = count == lanes && batch[lanes - 1] == b0 + lanes - 1;
    if (in_a_row) {
      std::memcpy(ii, &s.first[b0], sizeof ii);
      std::memcpy(jj, &s.second[b0], sizeof jj);
      rb = load_run(&s.radius[b0]);
      kn = load_run(&s.kn[b0]);  // per area, N/m^3
      ks = load_run(&s.ks[b0]);
      normal_strength = load_run(&s.normal_strength[b0]);
      shear_strength = load_run(&s.shear_strength[b0]);
      damping = load_run(&s.damping[b0]);
      fn = load_run(&s.normal_force[b0]);
      shear = load_vec3_run(&s.shear_force[b0]);
      twist = load_run(&s.twist_moment[b0]);
      bend = load_vec3_run(&s.bend_moment[b0]);
    } else {
      for (int l = 0; l < lanes; ++l) {
        const std::size_t b = batch[l < count ? l : 0];
        ii[l] = s.first[b];
        jj[l] = s.second[b];
        rb[l] = s.radius[b];
        kn[l] = s.kn[b];
        ks[l] = s.ks[b];
        normal_strength[l] = s.normal_strength[b];
        shear_strength[l] = s.shear_strength[b];
        damping[l] = s.damping[b];
        fn[l] = s.normal_force[b];
        shear.set(l, s.shear_force[b]);
        twist[l] = s.twist_moment[b];
        bend.set(l, s.bend_moment[b]);
      }
    }
    q.load(p, ii, jj);
    const auto& [d, vi, vj, wi, wj, ri, rj, mi, mj] = q;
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
    if (relaxation_time_ > 0.0) {  // a Maxwell element: the stored loads fade, the increments stay
      const double keep = std::exp(-dt / relaxation_time_);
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
    small_angle_cos_sin(spin, cs, sn);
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
  FIRN_KERNEL_INLINE static void small_angle_cos_sin(Lane a, Lane& c, Lane& s) {
    const Lane a2 = a * a;
    c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0));
    s = a * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)));
    for (int l = 0; l < lanes; ++l)
      if (!(std::abs(a[l]) < 1e-3)) {
        c[l] = std::cos(a[l]);
        s[l] = std::sin(a[l]);
      }
  }

  bool compression_breaks_ = false;
  double relaxation_time_ = 0.0;
};

}  // namespace

FIRN_BOND_PLUGIN(ParallelBond, "parallel_bond",
                 "Potyondy-Cundall parallel bonds: normal/shear force, twisting/bending moment, brittle failure")
