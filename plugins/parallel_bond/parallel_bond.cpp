// Parallel bonds (Potyondy & Cundall 2004): an elastic beam of radius Rb between
// two spheres carrying normal and shear force, twisting and bending moment,
// updated incrementally and turned with the bond each step; it breaks, for good,
// when the normal or the shear stress reaches its strength. Formulas: docs/model.md.
#include <firn/contact_models.hpp>
#include <firn/plugin.hpp>

#include <cmath>

namespace {

using namespace firn;

/// What a block's batches share: the step and what the loads keep of themselves over it.
struct ParallelBondConstants {
  double dt;
  double keep;  ///< exp(-dt / relaxation_time), 1 without relaxation
};

struct ParallelBondKernel {
  bool compression_breaks = false;
  double relaxation_time = 0.0;

  /// Computed once a block: a call to libm inside the batch loop would keep its values on the stack.
  ParallelBondConstants block_constants(const BondBlock& block) const {
    return {block.dt, relaxation_time > 0.0 ? std::exp(-block.dt / relaxation_time) : 1.0};
  }

  /// One batch. Returns false, nothing decided, where a bond spins by more than 1e-3 rad in the
  /// step and Exact is false: the loop then calls it again with Exact (libm's cos and sin).
  template <class Exact>
  FIRN_KERNEL_INLINE bool operator()(BondLanes& b, const ParallelBondConstants& k, BondResultLanes& out,
                                     Exact) const {
    const double dt = k.dt;
    const Lane rb = b.radius, kn = b.kn /* per area, N/m^3 */, ks = b.ks;
    const Vec3L n = b.normal;
    const Lane vn = b.normal_velocity;
    const Lane area = pi * rb * rb, inertia = 0.25 * pi * rb * rb * rb * rb, polar = 2.0 * inertia;
    Lane fn = b.normal_force, twist = b.twist_moment;
    Vec3L shear = b.shear_force, bend = b.bend_moment;
    if (k.keep < 1.0) {  // a Maxwell element: the stored loads fade, the increments stay
      fn *= k.keep;
      shear = k.keep * shear;
      twist *= k.keep;
      bend = k.keep * bend;
    }
    // Incremental update in the bond's current frame.
    fn -= kn * area * vn * dt;
    // The bond also turns about its own axis with the mean spin of its spheres (PFC).
    const Lane spin = b.axial_spin * dt;
    Lane cs, sn;
    if (!small_angle_cos_sin<Exact::value>(spin, cs, sn)) return false;
    turn_into_plane(shear, n);
    shear = cs * shear + sn * n.cross(shear);
    shear -= (ks * area * dt) * b.tangential_velocity;
    twist -= ks * polar * b.twist_rate * dt;
    turn_into_plane(bend, n);
    bend = cs * bend + sn * n.cross(bend);
    bend -= (kn * inertia * dt) * b.bend_rate;

    const Lane sigma = (compression_breaks ? lane_abs(fn) : -fn) / area + lane_sqrt(bend.squared_norm()) * rb / inertia;
    const Lane tau = lane_sqrt(shear.squared_norm()) / area + lane_abs(twist) * rb / polar;
    const Lane normal_ratio = sigma / b.normal_strength, shear_ratio = tau / b.shear_strength;
    out.stress_ratio = normal_ratio > shear_ratio ? normal_ratio : shear_ratio;
    out.breaks = (sigma >= b.normal_strength) | (tau >= b.shear_strength);

    Vec3L force = fn * n + shear;
    bool any_damping = false;
    for (int l = 0; l < b.count; ++l) any_damping |= b.damping[l] > 0.0;
    if (any_damping) {
      // Viscous damping as a fraction of critical for the bond springs, m* the pair's reduced mass.
      const Lane m = b.mass_i * b.mass_j / (b.mass_i + b.mass_j);
      force -= (2.0 * b.damping) * (lane_sqrt(kn * area * m) * vn * n + lane_sqrt(ks * area * m) * b.tangential_velocity);
    }
    out.force = force;
    out.moment = twist * n + bend;
    b.normal_force = fn;
    b.shear_force = shear;
    b.twist_moment = twist;
    b.bend_moment = bend;
    return true;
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
};

class ParallelBond final : public KernelBondLaw<ParallelBondKernel> {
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
    kernel_.compression_breaks = option_bool(options, "compression_breaks", false);
    kernel_.relaxation_time = option_number(options, "relaxation_time", 0.0);
    if (!(kernel_.relaxation_time >= 0.0) || !std::isfinite(kernel_.relaxation_time))
      throw Error("bond law parallel_bond: option 'relaxation_time' must be a number >= 0 (s)");
  }
};

}  // namespace

FIRN_BOND_PLUGIN(ParallelBond, "parallel_bond",
                 "Potyondy-Cundall parallel bonds: normal/shear force, twisting/bending moment, brittle failure")
