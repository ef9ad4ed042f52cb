// One step of velocity Verlet as named phases, in the order the physics runs:
//
//   1. first half kick and drift     v += dt/2 F/m, w += dt/2 T/I, x += dt v; F = m g, T = 0
//  1b. halo (over MPI ranks only)    the ghosts' positions and velocities from their owners
//   2. walls and tools move          prescribed, Lua or servo velocities at the step's start
//   3. rebuild check                 a new neighbour list when something moved half the skin (it
//                                    wraps a periodic domain and removes what left it)
//   4. pair forces                   the contact law on each listed pair
//   5. bond forces                   the bond law on each bond (brittle failure)
//   6. wall forces                   the contact law on each touching wall candidate
//   7. sums                          each particle adds its entries as second particle, then its walls'
//   8. tool forces                   mesh contacts, the law, forces on the particles and the tools
//   9. second half kick              v += dt/2 F/m, w += dt/2 T/I
//  10. end of step                   time, counters, the walls' and tools' work
//  11. watchdogs                     finite and bounded state, energy; the skin reviewed; then
//                                    built-in insertion's events (prepared at the next step)
//
// reference_step() below is that list, one particle at a time on one thread: the executable
// specification. The production step (schedule.cpp) runs the same phases fused over chunks and
// threads (1 with 9 of the step before, 4-7 per chunk). Both call the same code for them: the
// laws for 4-6 and 8, and for the particle phases 1, 7 and 9 the functions of
// ../particle_passes.hpp, which particle_pass<phases> fuses over a chunk (in lanes where the CPU
// has them, with the same IEEE operations). The production step gives the same particles bit for bit
// (tests/test_reference_step.cpp); only the walls' reaction forces are summed in another order
// (by chunk there, in one sum here), which changes them at rounding level.
#include "distributed.hpp"
#include "internal.hpp"

#include "../particle_passes.hpp"

namespace firn::detail {

bool Engine::move_walls_and_tools() {
  const double dt = config_.timestep;
  bool moved_far = false;
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    walls_[w].translate(dt * walls_[w].velocity);
    wall_travel_[w] += dt * walls_[w].velocity.norm();
    moved_far |= wall_travel_[w] > 0.5 * config_.skin;
  }
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    tools_[t].update_velocity(time_);
    tool_candidates_[t].travel += tools_[t].advance(dt);
    moved_far |= tool_candidates_[t].travel > 0.5 * config_.skin;
  }
  return moved_far;
}

void Engine::end_step() {
  const double dt = config_.timestep;
  // Work the walls and tools did on the particles this step (for the energy watchdog).
  for (const Wall& w : walls_) work_in_ -= dt * w.force.dot(w.velocity);
  for (const Tool& t : tools_) work_in_ -= dt * (t.force.dot(t.velocity()) + t.torque.dot(t.angular_velocity()));
  time_ += dt;
  ++step_;
  ++stats_.steps;
}

void Engine::run_steps(std::int64_t count) {
  while (count > 0) count -= advance(count);
}

void Engine::between_steps(bool rebuilt) {
  if (step_ % 1000 == 0) {  // a pass over the particles: cheap every 1000 steps
    check_state();
    remember_good_state();
  }
  if (step_ % energy_sample_every == 0) check_energy();
  if (!rebuilt && step_ % skin_review_every == 0) {
    const double smaller = choose_skin(/*rebuilding=*/false);
    if (smaller > 0.0) rebuild_neighbors(smaller);  // between steps: the forces of this one stand
  }
  if (!insertions_.empty()) insert_due();  // the particles it adds are prepared at the next step
}

void Engine::run_reference_steps(std::int64_t count) {
  for (std::int64_t s = 0; s < count; ++s) reference_step();
}

void Engine::reference_step() {
  if (!prepared_ || particles_.size() != prepared_particles_) prepare();
  ParticleStore& p = particles_;
  const std::size_t n = p.size();
  const double dt = config_.timestep, half = 0.5 * dt;

  // 1. First half kick and drift, with the forces of the step before; then gravity alone.
  const NeighborList* list = neighbors_.built_for(p) ? &neighbors_ : nullptr;
  bool particle_moved_far = false;
  for (std::size_t i = 0; i < n; ++i)
    particle_moved_far |= passes::first_half_kick_and_drift(p, i, half, dt, config_.gravity, list);

  // 1b. The halo (a distributed run): the ghosts' state from their owners; the ranks agree on a
  // new list.
  if (dist_) particle_moved_far = halo_phase(particle_moved_far);

  // 2. Walls and tools move.
  const bool wall_moved_far = move_walls_and_tools();

  // 3. Rebuild check (a build wraps the particles into a periodic domain and removes those that
  // left it or entered a sink: the count may change here).
  const bool rebuilt = particle_moved_far || wall_moved_far || !list;
  if (rebuilt) rebuild_neighbors(choose_skin(/*rebuilding=*/true));
  const std::size_t kept = p.size();

  // 4. Pair forces: what a pair gives its first particle goes into that particle's force,
  // what it gives the second into the second's entry (on_second, summed in 7).
  ForcePassCounts counts;
  if (law_ && !neighbors_.first.empty()) {
    PairBlock block{&p, neighbors_.first.data(), neighbors_.second.data(), neighbors_.first.size(),
                    pair_history_.data(), pair_in_contact_.data(), p.force.data(), p.torque.data(),
                    pair_forces_.on_second.data(), pair_forces_.second_slot.data(), dt};
    block.periodic = periodic_or_null();
    law_->particle_pairs(block);
    counts.touching = block.touching;
  }

  // 5. Bond forces, the same way.
  const bool bonded = bond_law_ && bonds_.size() > 0;
  if (bonded) {
    BondBlock block{&p, &bonds_, 0, bonds_.size(), p.force.data(), p.torque.data(), bond_forces_.on_second.data(),
                    bond_forces_.second_slot.data(), dt, time_ + dt};
    block.periodic = periodic_or_null();
    bond_law_->bonds(block);
    counts.broken = block.newly_broken;
  }

  // 6. Wall forces: each candidate's result in its slot, summed in 7; the walls' reactions.
  const bool walled = law_ && !candidate_particle_.empty();
  std::vector<Vec3> on_walls(walls_.size(), Vec3::Zero());
  if (walled) counts.wall_touching = wall_contacts_of(0, candidate_particle_.size(), wall_scratch_[0], on_walls.data());
  for (std::size_t w = 0; w < walls_.size(); ++w) walls_[w].force = -on_walls[w];
  reduce_wall_forces();
  record_force_pass(counts, 0.0);

  // 7. Sums: each particle adds its entries in a fixed order, pairs, bonds, walls.
  const passes::ParticleEntries entries = particle_entries();
  for (std::size_t i = 0; i < kept; ++i) passes::sum_entries(p, i, entries);

  // 8. Tool forces (the pass for a team of one thread).
  if (!tools_.empty()) tool_pass_in_team();

  // 9. Second half kick.
  for (std::size_t i = 0; i < kept; ++i) passes::second_half_kick(p, i, half);

  // 10. End of step, 11. watchdogs.
  end_step();
  between_steps(rebuilt);
}

}  // namespace firn::detail
