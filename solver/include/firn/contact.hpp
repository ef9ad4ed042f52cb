#pragma once
// What contact laws and the solver exchange: the lanes a law's kernel sees (ContactLanes,
// ResultLanes, the history and coefficient helpers), the blocks of pairs and wall contacts the
// solver hands a law, and the virtual interface (ContactLaw), called once per block. To write a
// law, see firn/contact_law.hpp and docs/plugins.md.
#include <firn/domain.hpp>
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
  Vec3Of<W> d{};  ///< xi - xj (between nearest images on a periodic domain's axes)
  Vec3Of<W> vi{}, vj{}, wi{}, wj{};
  LaneOf<W> ri{}, rj{}, mi{}, mj{};

  FIRN_LANE_INLINE void load(const ParticleStore& p, const Index* i, const Index* j,
                             const PeriodicBox* periodic = nullptr) {
    d = gather_vec3s<W>(p.position.data(), i) - gather_vec3s<W>(p.position.data(), j);
    if (periodic) periodic->nearest_image<W>(d);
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
  const PeriodicBox* periodic = nullptr;  ///< the domain's periodic axes, or nullptr: none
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

}  // namespace firn
