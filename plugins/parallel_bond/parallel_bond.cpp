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
             "tension only"}};
  }

  void configure(const Options& options) override {
    check_options("bond law parallel_bond", options, option_specs());
    compression_breaks_ = option_bool(options, "compression_breaks", false);
  }

  void bonds(BondBlock& block) const override {
    const ParticleStore& p = *block.particles;
    BondStore& s = *block.bonds;
    const double dt = block.dt;
    std::size_t newly_broken = 0;
    for (std::size_t b = block.begin; b < block.end; ++b) {
      if (s.broken[b]) continue;
      const Index i = s.first[b], j = s.second[b];
      const Vec3 d = p.position[i] - p.position[j];
      const double dist = d.norm();
      const Vec3 n = d / dist;
      const double gap = p.radius[i] + p.radius[j] - dist;  // < 0 in tension
      const double ai = p.radius[i] - 0.5 * gap, aj = p.radius[j] - 0.5 * gap;
      const Vec3 v = p.velocity[i] - p.velocity[j] - (ai * p.angular_velocity[i] + aj * p.angular_velocity[j]).cross(n);
      const double vn = v.dot(n);
      const Vec3 vt = v - vn * n;
      const Vec3 w = p.angular_velocity[i] - p.angular_velocity[j];  // the full relative rotation rate
      const double wn = w.dot(n);
      const Vec3 wb = w - wn * n;

      const double rb = s.radius[b];
      const double area = pi * rb * rb, inertia = 0.25 * pi * rb * rb * rb * rb, polar = 2.0 * inertia;
      const double kn = s.kn[b];  // per area, N/m^3
      const double ks = s.ks[b];
      // Incremental update in the bond's current frame.
      s.normal_force[b] -= kn * area * vn * dt;
      // The bond also turns about its own axis with the mean spin of its spheres (PFC).
      const double spin = 0.5 * (p.angular_velocity[i] + p.angular_velocity[j]).dot(n) * dt;
      const double cs = std::cos(spin), sn = std::sin(spin);
      turn_into_plane(s.shear_force[b], n);
      s.shear_force[b] = cs * s.shear_force[b] + sn * n.cross(s.shear_force[b]);
      s.shear_force[b] -= ks * area * vt * dt;
      s.twist_moment[b] -= ks * polar * wn * dt;
      turn_into_plane(s.bend_moment[b], n);
      s.bend_moment[b] = cs * s.bend_moment[b] + sn * n.cross(s.bend_moment[b]);
      s.bend_moment[b] -= kn * inertia * wb * dt;

      const double fn = s.normal_force[b];
      const double sigma = (compression_breaks_ ? std::abs(fn) : -fn) / area + s.bend_moment[b].norm() * rb / inertia;
      const double tau = s.shear_force[b].norm() / area + std::abs(s.twist_moment[b]) * rb / polar;
      s.stress_ratio[b] = std::max(sigma / s.normal_strength[b], tau / s.shear_strength[b]);
      if (sigma >= s.normal_strength[b] || tau >= s.shear_strength[b]) {
        s.broken[b] = 1;
        s.break_time[b] = block.time;
        ++newly_broken;
        continue;  // a broken bond carries nothing from this step on
      }

      Vec3 force = fn * n + s.shear_force[b];
      if (s.damping[b] > 0.0) {
        // Viscous damping as a fraction of critical for the bond springs, m* the pair's reduced mass.
        const double m = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
        force -= 2.0 * s.damping[b] * (std::sqrt(kn * area * m) * vn * n + std::sqrt(ks * area * m) * vt);
      }
      const Vec3 moment = s.twist_moment[b] * n + s.bend_moment[b];
      const Vec3 nxf = n.cross(force);
      BondForce& o = block.out[b];
      o.force = force;
      o.torque_i = -ai * nxf + moment;
      o.torque_j = -aj * nxf - moment;
    }
    block.newly_broken = newly_broken;
  }

 private:
  bool compression_breaks_ = false;
};

}  // namespace

FIRN_BOND_PLUGIN(ParallelBond, "parallel_bond",
                 "Potyondy-Cundall parallel bonds: normal/shear force, twisting/bending moment, brittle failure")
