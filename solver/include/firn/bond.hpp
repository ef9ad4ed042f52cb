#pragma once
// Bonds between particles (sintered snow) and the bond-law plugin interface.
// A bond law is a plugin like a contact law; the solver hands it whole blocks
// of bonds. Bonds that break stay in the store (state broken) for the output.
#include <firn/domain.hpp>
#include <firn/lanes.hpp>
#include <firn/options.hpp>
#include <firn/particles.hpp>

#include <string>
#include <vector>

namespace firn {

/// Parameters shared by a set of bonds (one `sim:bond` call).
struct BondParameters {
  double radius_ratio = 0.2;        ///< bond radius / min(Ri, Rj), -
  double normal_stiffness = 9e10;   ///< kn, stiffness per area, N/m^3 (= Eb / L)
  double young = 0.0;               ///< Eb, Pa; when > 0 it sets kn = Eb / L per bond instead
  double shear_stiffness = 0.0;     ///< ks, N/m^3; 0 means kn / (2 (1 + poisson))
  double poisson = 0.3;             ///< used for ks when shear_stiffness is 0
  double normal_strength = 2e6;     ///< Pa
  double shear_strength = 2e6;      ///< Pa
  double damping = 0.0;             ///< fraction of critical damping of the bond's normal and shear springs
  void validate() const;            ///< throws firn::Error naming the field
};

/// Structure of arrays, one entry per bond. Particle indices follow the
/// particle store (the solver renumbers them when it re-sorts particles).
struct BondStore {
  std::vector<Index> first, second;        ///< particles i and j
  std::vector<double> radius;              ///< Rb, m
  std::vector<double> rest_length;         ///< centre distance at creation, m
  std::vector<double> kn, ks;              ///< stiffness per area, N/m^3
  std::vector<double> normal_strength, shear_strength, damping;
  std::vector<double> normal_force;        ///< on i along n (> 0 compression, < 0 tension), N
  std::vector<Vec3> shear_force;           ///< on i, in the tangent plane, N
  std::vector<double> twist_moment;        ///< on i about n, N m
  std::vector<Vec3> bend_moment;           ///< on i, in the tangent plane, N m
  std::vector<double> stress_ratio;        ///< max(sigma / sigma_c, tau / tau_c) at the last step
  std::vector<std::uint8_t> broken;        ///< 1 once broken
  std::vector<double> break_time;          ///< s; -1 while intact

  std::size_t size() const { return first.size(); }
  std::size_t intact() const;
  /// Adds an unloaded bond between particles i and j at distance `length`.
  void add(Index i, Index j, double length, double min_radius, const BondParameters& p);
  /// Follows a re-sort of the particles (new index of each old one), keeping
  /// first < second and the bonds ordered by first (the solver's threads rely on it). A bond
  /// of a particle whose new index is negative (removed) is removed with it.
  void renumber(const std::vector<Index>& new_index_of_old);
  /// Keeps bonds order[0], order[1], ... (in that order) and drops the others.
  void keep(const std::vector<std::size_t>& order);
};

/// A slice [begin, end) of the bond store, sorted by first particle: all the bonds of the
/// particles it starts from. For each intact bond b the law adds what it gives particle i to
/// force_first[i] and torque_first[i], and writes what it gives j at on_second[second_slot[b]];
/// a bond that breaks gets zeros there, so the solver sums each particle's entries without
/// looking at which bonds are intact.
struct BondBlock {
  const ParticleStore* particles;
  BondStore* bonds;
  std::size_t begin, end;
  Vec3* force_first;                ///< per particle: the law adds the force on i
  Vec3* torque_first;               ///< per particle: the law adds the torque on i
  ForceOnParticle* on_second;       ///< indexed by second_slot[bond]
  const std::size_t* second_slot;   ///< indexed by bond
  double dt;
  double time;              ///< time at the end of this step (break times)
  std::size_t newly_broken = 0;  ///< out
  const PeriodicBox* periodic = nullptr;  ///< the domain's periodic axes, or nullptr: none
};

/// `lanes` bonds as a law sees them: geometry in the world frame, from the spheres' present
/// state, and the bond's section, strengths and loads (from the store; the loads are updated
/// by the kernel). Lanes past `count` repeat lane 0 and are not stored.
struct BondLanes {
  int count;                    ///< lanes in use
  Vec3L normal;                 ///< unit, from j toward i
  Lane gap;                     ///< ri + rj - distance, m (< 0 in tension)
  Lane lever_i, lever_j;        ///< from each centre to the bond's middle, m
  Lane normal_velocity;         ///< v . n of i relative to j at the bond, m/s (< 0 closing)
  Vec3L tangential_velocity;    ///< the rest of that velocity, m/s
  Lane twist_rate;              ///< (wi - wj) . n, rad/s
  Vec3L bend_rate;              ///< (wi - wj) across n, rad/s
  Lane axial_spin;              ///< 0.5 (wi + wj) . n: the bond's own turn about its axis, rad/s
  Lane mass_i, mass_j;          ///< kg
  Lane radius, kn, ks;          ///< Rb (m), stiffness per area (N/m^3)
  Lane normal_strength, shear_strength, damping;
  Lane normal_force, twist_moment;  ///< on i: last step's, then the kernel's (N, N m)
  Vec3L shear_force, bend_moment;   ///< on i, in the bond's plane
};

/// What the kernel returns: acting on particle i (j gets the opposite force and moment, and the
/// loop adds the lever arms' torques), max(sigma / sigma_c, tau / tau_c), and which lanes broke.
struct BondResultLanes {
  Vec3L force, moment;
  Lane stress_ratio;
  LaneMask breaks;
};

class BondLaw {
 public:
  virtual ~BondLaw() = default;
  virtual std::string name() const = 0;
  virtual std::vector<OptionSpec> option_specs() const = 0;
  virtual void configure(const Options& options) = 0;
  virtual void bonds(BondBlock& block) const = 0;
};

}  // namespace firn
