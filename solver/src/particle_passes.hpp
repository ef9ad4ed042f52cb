#pragma once
// The particle phases of a step (1 the first half kick and drift, 7 the sum of each particle's
// force entries, 9 the second half kick: solver/src/engine/step.cpp), each written once for one
// particle, and particle_pass<phases>, which runs a chosen sequence of them over a range of
// particles: four at a time in lanes (firn/lanes.hpp) where the CPU has AVX2 (`run` below); a
// range's last few particles, and every particle in the portable build, one at a time with the
// same IEEE operations, so a particle's result does not depend on where the threads' ranges
// start or on the CPU.
#include <firn/contact.hpp>
#include <firn/lanes.hpp>
#include <firn/neighbor.hpp>
#include <firn/particles.hpp>

#include <cstddef>
#include <cstring>
#include <type_traits>

namespace firn::passes {

/// The particle phases of a step (solver/src/engine/step.cpp numbers them), one particle at a time:
/// the executable specification, which reference_step() runs in turn over all particles and
/// particle_pass() below fuses over a chunk.

/// Particle i's force and torque before the force pass adds its contacts: gravity alone.
FIRN_LANE_INLINE void reset_force(ParticleStore& p, std::size_t i, const Vec3& gravity) {
  p.force[i] = p.mass[i] * gravity;
  p.torque[i] = Vec3::Zero();
}

/// 1. Particle i's first half kick and drift with the forces of the step before (h = dt / 2), then
/// its force and torque for the next force pass: gravity alone. Returns whether it moved too far
/// since `list` was built (NeighborList::moved_too_far; nullptr: not checked).
FIRN_LANE_INLINE bool first_half_kick_and_drift(ParticleStore& p, std::size_t i, double h, double dt,
                                                const Vec3& gravity, const NeighborList* list) {
  if (!(p.flags[i] & ParticleStore::fixed)) {
    p.velocity[i] += h * p.inv_mass[i] * p.force[i];
    p.angular_velocity[i] += h * p.inv_inertia[i] * p.torque[i];
    p.position[i] += dt * p.velocity[i];
  }
  reset_force(p, i, gravity);
  return list && list->moved_too_far(i, p.position[i]);
}

/// A force and a torque, 6 doubles, as one 4-double and one 2-double vector: (fx fy fz tx) (ty tz).
struct Wrench {
  Lane a;
  Lane2 b;
};
static_assert(sizeof(ForceOnParticle) == 6 * sizeof(double) && sizeof(ContactResult) == 6 * sizeof(double),
              "entries are summed as 6 consecutive doubles: force, then torque");

/// Adds entries [begin, end) of an array of ForceOnParticle or ContactResult, in order, to (a, b).
template <class Entry>
FIRN_LANE_INLINE void add_entries(Lane& a, Lane2& b, const Entry* e, std::size_t begin, std::size_t end) {
  for (std::size_t k = begin; k < end; ++k) {
    const double* q = e[k].force.data();
    Lane ea;
    Lane2 eb;
    std::memcpy(&ea, q, sizeof ea);
    std::memcpy(&eb, q + 4, sizeof eb);
    a += ea;
    b += eb;
  }
}

/// The torque member of each kind of entry.
constexpr Vec3 ForceOnParticle::*torque_of(const ForceOnParticle*) { return &ForceOnParticle::torque; }
constexpr Vec3 ContactResult::*torque_of(const ContactResult*) { return &ContactResult::rolling_torque; }

/// The entries each particle sums after its own force and torque: the pairs' and bonds' as
/// second particle, the wall contacts' (start arrays as Simulation::ForcesByParticle's).
struct ParticleEntries {
  const ForceOnParticle* pair;
  const std::size_t* pair_start;
  const ForceOnParticle* bond;  ///< nullptr: no bonds
  const std::size_t* bond_start;
  const ContactResult* wall;    ///< nullptr: no wall candidates
  const std::size_t* wall_start;
};

/// Particle i's force and torque plus its entries, summed in the order entries are listed.
FIRN_LANE_INLINE Wrench summed(const ParticleStore& p, std::size_t i, const ParticleEntries& e) {
  const Vec3& f = p.force[i];
  const Vec3& t = p.torque[i];
  Lane a{f.x(), f.y(), f.z(), t.x()};
  Lane2 b{t.y(), t.z()};
  add_entries(a, b, e.pair, e.pair_start[i], e.pair_start[i + 1]);
  if (e.bond) add_entries(a, b, e.bond, e.bond_start[i], e.bond_start[i + 1]);
  if (e.wall) add_entries(a, b, e.wall, e.wall_start[i], e.wall_start[i + 1]);
  return {a, b};
}

/// Forces and torques of the lanes' particles.
struct WrenchLanes {
  Vec3L force, torque;
};

/// Particles i .. i + 3's force and torque plus their entries (summed()), in lanes.
FIRN_LANE_INLINE WrenchLanes summed_lanes(const ParticleStore& p, std::size_t i, const ParticleEntries& e) {
  const Wrench w[lanes] = {summed(p, i, e), summed(p, i + 1, e), summed(p, i + 2, e), summed(p, i + 3, e)};
  // Transposed into the lanes: w[l].a = (fx fy fz tx) of lane l, w[l].b = (ty tz).
  Lane r[4];
  rows_of_4(w[0].a, w[1].a, w[2].a, w[3].a, r);
  return {{r[0], r[1], r[2]},
          {r[3], Lane{w[0].b[0], w[1].b[0], w[2].b[0], w[3].b[0]}, Lane{w[0].b[1], w[1].b[1], w[2].b[1], w[3].b[1]}}};
}

/// Particle i's force and torque plus its entries, with Eigen's 3-vectors (in SSE2, summed()
/// costs more); the same sums as summed().
FIRN_LANE_INLINE void summed_one(const ParticleStore& p, std::size_t i, const ParticleEntries& e, Vec3& f, Vec3& t) {
  f = p.force[i];
  t = p.torque[i];
  const auto add = [&](const auto* entry, const std::size_t* start) FIRN_LAMBDA_INLINE {
    for (std::size_t k = start[i]; k < start[i + 1]; ++k) {
      f += entry[k].force;
      t += entry[k].*torque_of(entry);
    }
  };
  add(e.pair, e.pair_start);
  if (e.bond) add(e.bond, e.bond_start);
  if (e.wall) add(e.wall, e.wall_start);
}

/// 7. Particle i's force and torque plus its entries, in the order they are listed.
FIRN_LANE_INLINE void sum_entries(ParticleStore& p, std::size_t i, const ParticleEntries& e) {
  Vec3 f, t;
  summed_one(p, i, e, f, t);
  p.force[i] = f;
  p.torque[i] = t;
}

/// 9. Particle i's second half kick with its summed force and torque.
FIRN_LANE_INLINE void second_half_kick(ParticleStore& p, std::size_t i, double h) {
  if (p.flags[i] & ParticleStore::fixed) return;
  p.velocity[i] += h * p.inv_mass[i] * p.force[i];
  p.angular_velocity[i] += h * p.inv_inertia[i] * p.torque[i];
}

/// Which of the particle phases a pass runs, in this order on each particle: 7 the sums, 9 the
/// second half kick, 1 the (next step's) first half kick and drift.
struct ParticlePhases {
  bool sums = false;
  bool second_half_kick = false;
  bool first_half_kick_and_drift = false;
};

/// The phases `ph` of particle i, one after the other (e: the entries, for the sums).
template <ParticlePhases ph>
FIRN_LANE_INLINE bool particle_phases(ParticleStore& p, std::size_t i, const ParticleEntries* e, double h, double dt,
                                      const Vec3& gravity, const NeighborList* list) {
  if constexpr (ph.sums) sum_entries(p, i, *e);
  if constexpr (ph.second_half_kick) second_half_kick(p, i, h);
  if constexpr (ph.first_half_kick_and_drift) return first_half_kick_and_drift(p, i, h, dt, gravity, list);
  return false;
}

/// Where the lanes' particles (4 from `first`) are fixed: not integrated.
FIRN_LANE_INLINE LaneMask fixed_lanes(const ParticleStore& p, std::size_t first) {
  LaneMask m;
  for (int l = 0; l < lanes; ++l) m[l] = p.flags[first + static_cast<std::size_t>(l)] & ParticleStore::fixed;
  return m != 0;
}

/// After the lanes' first half kick (velocities v): their force m g and torque zero for the next
/// force pass, the drift, and where they moved too far since built_at (NeighborList::moved_too_far
/// in lanes, NaN: moved; built_at nullptr: not checked).
FIRN_LANE_INLINE LaneMask reset_and_drift_lanes(ParticleStore& p, std::size_t i, LaneMask fixed, const Vec3L& v,
                                                double dt, const Vec3& gravity, const Vec3* built_at, double reach2) {
  const Lane m = load_run(&p.mass[i]);
  store_vec3_run(&p.force[i], {m * gravity.x(), m * gravity.y(), m * gravity.z()});
  store_vec3_run(&p.torque[i], Vec3L{});
  const Vec3L x = load_vec3_run(&p.position[i]);
  const Vec3L moved_to = select(fixed, x, x + dt * v);
  store_vec3_run(&p.position[i], moved_to);
  if (!built_at) return LaneMask{};
  return ~((moved_to - load_vec3_run(built_at + i)).squared_norm() <= reach2);
}

/// The phases `ph` of particles [begin, end), each particle's phases in turn while its data are
/// at hand. In lanes (in_lanes, 4 particles at a time) the sums and the velocities stay in
/// registers between the phases, with the same IEEE operations as particle_phases(), which runs
/// the range's last few particles (and every particle in the portable build: SSE2 has no
/// shuffles of 4 doubles, so the transposes would cost more than they save). Returns whether a
/// particle moved too far since `list` was built (with the first half kick and drift).
template <ParticlePhases ph, bool in_lanes>
FIRN_LANE_INLINE bool particle_pass(ParticleStore& p, std::size_t begin, std::size_t end, const ParticleEntries* e,
                                    double h, double dt, const Vec3& gravity, const NeighborList* list) {
  const Vec3* built_at = list ? list->built_at().data() : nullptr;
  const double reach2 = list ? list->rebuild_reach2() : 0.0;
  LaneMask moved{};
  std::size_t i = begin;
  for (; in_lanes && i + lanes <= end; i += lanes) {
    const LaneMask fixed = fixed_lanes(p, i);
    Vec3L f = load_vec3_run(&p.force[i]), t = load_vec3_run(&p.torque[i]);
    if constexpr (ph.sums) {
      const WrenchLanes w = summed_lanes(p, i, *e);
      f = w.force;
      t = w.torque;
      if constexpr (!ph.first_half_kick_and_drift) {  // (the first half kick resets them)
        store_vec3_run(&p.force[i], f);
        store_vec3_run(&p.torque[i], t);
      }
    }
    if constexpr (ph.second_half_kick || ph.first_half_kick_and_drift) {
      // (h / m) f as the one-particle kick computes it: bitwise the same.
      const Lane hm = h * load_run(&p.inv_mass[i]), hi = h * load_run(&p.inv_inertia[i]);
      Vec3L v = load_vec3_run(&p.velocity[i]), w = load_vec3_run(&p.angular_velocity[i]);
      constexpr int kicks = int{ph.second_half_kick} + int{ph.first_half_kick_and_drift};
      for (int k = 0; k < kicks; ++k) {
        v = select(fixed, v, v + hm * f);
        w = select(fixed, w, w + hi * t);
      }
      store_vec3_run(&p.velocity[i], v);
      store_vec3_run(&p.angular_velocity[i], w);
      if constexpr (ph.first_half_kick_and_drift)
        moved |= reset_and_drift_lanes(p, i, fixed, v, dt, gravity, built_at, reach2);
    }
  }
  bool any = !none_set(moved);
  for (; i < end; ++i) any |= particle_phases<ph>(p, i, e, h, dt, gravity, list);
  return any;
}

/// Runs pass(std::true_type) in lanes where the lane loops are compiled for AVX2 or better, else
/// pass(std::false_type) one particle at a time.
template <class Pass>
void run(const Pass& pass) {
  if (lane_code() == LaneCode::portable) return pass(std::false_type{});
  run_lanes([&](auto) FIRN_LAMBDA_INLINE { pass(std::true_type{}); });  // 4 lanes in every version
}

}  // namespace firn::passes
