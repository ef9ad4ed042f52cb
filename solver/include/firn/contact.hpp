#pragma once
// Contact laws. A law is a plugin; the solver hands it whole blocks of contacts
// so that dispatch is virtual once per block. The per-contact maths is a small
// "kernel" struct that the templates below inline into the block loops.
#include <firn/material.hpp>
#include <firn/options.hpp>
#include <firn/particles.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

/// Kernel call operators are forced inline into the block loops: the compiler
/// otherwise keeps them out of line, a call per contact (measured: about half the pair time).
#define FIRN_KERNEL_INLINE __attribute__((always_inline)) inline

namespace firn {

/// One contact as a law sees it: geometry and kinematics in the world frame.
struct ContactPoint {
  Vec3 normal;            ///< unit normal, pointing from the other body toward particle i
  double overlap;         ///< m, > 0
  double radius_eff;      ///< R* = Ri Rj / (Ri + Rj), or Ri against a wall
  double mass_eff;        ///< m* = mi mj / (mi + mj), or mi against a wall
  Vec3 velocity;          ///< velocity of i's material point at the contact relative to the other body's
  Vec3 angular_velocity;  ///< wi - wj (rolling); wi against a wall
  Index pair;             ///< index into the material pair table
};

/// What the law returns for one contact: acting on particle i.
struct ContactResult {
  Vec3 force = Vec3::Zero();           ///< total contact force on i
  Vec3 rolling_torque = Vec3::Zero();  ///< torque on i besides the lever-arm torque of `force`
};

/// Force of one pair on i (-force on j) and the torques on both: written per pair
/// so the solver can sum them per particle in a fixed order, whatever the threads.
struct PairForce {
  Vec3 force, torque_i, torque_j;
};

/// A block of particle-particle pairs from the neighbour list (half list: i < j once).
/// The law writes out[k] for each touching pair and sets in_contact[k] to whether it touches.
struct PairBlock {
  const ParticleStore* particles;
  const Index* first;     ///< particle i of each pair
  const Index* second;    ///< particle j of each pair
  std::size_t count;
  double* history;        ///< history_size() doubles per pair, zero for a new contact
  std::uint8_t* in_contact;  ///< per pair: touching at the last step (its history may be non-zero)
  PairForce* out;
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
//   bool rolling() const;   // false: angular velocity and rolling torque are skipped
//   FIRN_KERNEL_INLINE void operator()(const ContactPoint&, double dt, double* history, ContactResult&) const;

template <class Kernel>
void run_pair_block(const Kernel& kernel, PairBlock& b) {
  const ParticleStore& p = *b.particles;
  const Vec3* x = p.position.data();
  const Vec3* v = p.velocity.data();
  const Vec3* w = p.angular_velocity.data();
  const double* r = p.radius.data();
  const double* m = p.mass.data();
  const Index* mat = p.material.data();
  const Index nmat_stride = kernel.material_count();
  constexpr int hs = Kernel::history_size;
  std::size_t touching = 0;
  for (std::size_t k = 0; k < b.count; ++k) {
    const Index i = b.first[k], j = b.second[k];
    double* h = b.history + k * hs;
    const Vec3 d = x[i] - x[j];
    const double rsum = r[i] + r[j];
    const double dist2 = d.squaredNorm();
    if (dist2 >= rsum * rsum) {
      if (b.in_contact[k]) {  // just separated: the pair forgets its history
        for (int q = 0; q < hs; ++q) h[q] = 0.0;
        b.in_contact[k] = 0;
      }
      continue;
    }
    b.in_contact[k] = 1;
    ++touching;
    const double inv_dist = 1.0 / std::sqrt(dist2);
    ContactPoint c;
    c.normal = d * inv_dist;
    c.overlap = rsum - dist2 * inv_dist;
    const double ai = r[i] - 0.5 * c.overlap, aj = r[j] - 0.5 * c.overlap;
    // R* = ri rj / (ri + rj) and m* = mi mj / (mi + mj) with one division.
    const double msum = m[i] + m[j];
    const double inv = 1.0 / (rsum * msum);
    c.radius_eff = r[i] * r[j] * msum * inv;
    c.mass_eff = m[i] * m[j] * rsum * inv;
    c.velocity = v[i] - v[j] - (ai * w[i] + aj * w[j]).cross(c.normal);
    if (kernel.rolling()) c.angular_velocity = w[i] - w[j];
    c.pair = mat[i] * nmat_stride + mat[j];
    ContactResult res;
    kernel(c, b.dt, h, res);
    const Vec3 nxf = c.normal.cross(res.force);
    PairForce& o = b.out[k];
    o.force = res.force;
    o.torque_i = -ai * nxf + res.rolling_torque;
    o.torque_j = -aj * nxf - res.rolling_torque;
  }
  b.touching = touching;
}

template <class Kernel>
void run_wall_block(const Kernel& kernel, WallBlock& b) {
  const ParticleStore& p = *b.particles;
  for (std::size_t k = 0; k < b.count; ++k) {
    const WallContact& wc = b.contacts[k];
    const Index i = wc.particle;
    const double a = p.radius[i] - wc.overlap;
    ContactPoint c;
    c.normal = wc.normal;
    c.overlap = wc.overlap;
    c.radius_eff = p.radius[i];
    c.mass_eff = p.mass[i];
    c.velocity = p.velocity[i] - a * p.angular_velocity[i].cross(wc.normal) - wc.wall_velocity;
    c.angular_velocity = p.angular_velocity[i];
    c.pair = wc.pair;
    ContactResult& res = b.results[k];
    res = ContactResult{};
    kernel(c, b.dt, wc.history, res);
    // The lever-arm torque is folded in here so the solver only adds results.
    res.rolling_torque += -a * wc.normal.cross(res.force);
  }
}

/// Implements the virtual block interface for a kernel type; a plugin derives from this.
template <class Kernel>
class KernelContactLaw : public ContactLaw {
 public:
  int history_size() const override { return Kernel::history_size; }
  void particle_pairs(PairBlock& block) const override { run_pair_block(kernel_, block); }
  void wall_contacts(WallBlock& block) const override { run_wall_block(kernel_, block); }

 protected:
  Kernel kernel_;
};

}  // namespace firn
