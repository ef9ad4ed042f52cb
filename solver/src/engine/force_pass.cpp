// The force pass: pair, bond and wall forces by chunks of particles as first, then each
// particle's sum of its entries (as second particle, against walls) in a fixed order.
#include "distributed.hpp"
#include "internal.hpp"

#include "../particle_passes.hpp"

namespace firn::detail {

void Engine::compute_forces(bool advance_bonds, double half_kick) {
  const auto t0 = Clock::now();
  ForcePassCounts counts;
  share_force_pass();
#pragma omp parallel num_threads(threads_)
  {
    pairs_pass(advance_bonds, /*reset_forces=*/true, counts);
#pragma omp barrier
    sums_pass(queues_->sums[0], half_kick, /*drift_list=*/nullptr, /*drift=*/false);
  }
  finish_force_pass(counts, seconds_since(t0));
  if (!tools_.empty()) compute_tool_contacts();
}

void Engine::pairs_pass(bool advance_bonds, bool reset_forces, ForcePassCounts& counts, std::uint64_t stamp) {
  ParticleStore& p = particles_;
  const std::size_t n = p.size();
  const std::size_t nbonds = bond_law_ ? bonds_.size() : 0;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  const std::size_t ncand = law_ ? candidate_particle_.size() : 0;
  std::size_t touching = 0, broken = 0, wall_touching = 0;
  // Each pair, bond and wall contact writes its own result; every particle then sums its
  // results in a fixed order (sums_pass). No thread writes where another does, and the sums do
  // not depend on the number of threads.
  const int t = thread_id();
  // Chunks of particles with their pairs and bonds as first, so the pair law can add to
  // particle i's force while no other thread does.
  queues_->pairs.run(t, [&](std::size_t c) {
    const std::size_t first_particle = chunk_start_[c], end_particle = chunk_start_[c + 1];
    if (reset_forces)
      for (std::size_t i = first_particle; i < end_particle; ++i) passes::reset_force(p, i, config_.gravity);
    const std::size_t begin = n > 0 ? pair_forces_.first_start[first_particle] : 0;
    const std::size_t end = n > 0 ? pair_forces_.first_start[end_particle] : 0;
    if (law_ && end > begin) {
      PairBlock block{&p,
                      neighbors_.first.data() + begin,
                      neighbors_.second.data() + begin,
                      end - begin,
                      pair_history_.data() + begin * hs,
                      pair_in_contact_.data() + begin,
                      p.force.data(),
                      p.torque.data(),
                      pair_forces_.on_second.data(),
                      pair_forces_.second_slot.data() + begin,
                      config_.timestep};
      block.periodic = periodic_or_null();
      law_->particle_pairs(block);
      touching += block.touching;
    }
    if (nbonds > 0) {
      const auto tb = Clock::now();
      // prepare()'s pass gives the forces of the bonds' present state: no increment.
      const double bond_dt = advance_bonds ? config_.timestep : 0.0;
      // The bonds of the same particles as first: bonds_ is sorted by first too.
      BondBlock block{&p,
                      &bonds_,
                      bond_forces_.first_start[first_particle],
                      bond_forces_.first_start[end_particle],
                      p.force.data(),
                      p.torque.data(),
                      bond_forces_.on_second.data(),
                      bond_forces_.second_slot.data(),
                      bond_dt,
                      time_ + bond_dt};
      block.periodic = periodic_or_null();
      bond_law_->bonds(block);
      broken += block.newly_broken;
      if (t == 0) counts.bond_seconds += seconds_since(tb);
    }
    if (ncand > 0) {  // the same particles' wall candidates
      const auto tw = Clock::now();
      wall_touching += wall_contacts_of(candidate_start_[first_particle], candidate_start_[end_particle],
                                        wall_scratch_[static_cast<std::size_t>(t)],
                                        chunk_wall_force_.data() + c * walls_.size());
      if (t == 0) counts.wall_seconds += seconds_since(tw);
    }
    if (stamp > 0) queues_->pairs_done[c].value.store(stamp, std::memory_order_release);
  });
#pragma omp atomic
  counts.touching += touching;
#pragma omp atomic
  counts.broken += broken;
#pragma omp atomic
  counts.wall_touching += wall_touching;
  if (stamp > 0) queues_->threads_past_pairs.fetch_add(1, std::memory_order_release);
}

bool Engine::sums_pass(ChunkQueue& queue, double half_kick, const NeighborList* drift_list, bool drift,
                           std::uint64_t writers_stamp) {
  ParticleStore& p = particles_;
  const double dt = config_.timestep;
  // Each particle adds its entries (as second particle, against walls) to what gravity, the
  // pairs and bonds as first gave it.
  const passes::ParticleEntries entries = particle_entries();
  bool moved = false;
  queue.run(thread_id(), [&](std::size_t c) {
    const std::size_t begin = chunk_start_[c], end = chunk_start_[c + 1];
    if (writers_stamp > 0)
      for (std::size_t w = chunk_writers_from_[c]; w <= c; ++w)
        wait_until([&] { return queues_->pairs_done[w].value.load(std::memory_order_acquire) == writers_stamp; });
    passes::run([&](auto in_lanes) FIRN_LAMBDA_INLINE {
      constexpr passes::ParticlePhases sums{.sums = true}, sums_and_kick{.sums = true, .second_half_kick = true},
          sums_kick_and_drift{.sums = true, .second_half_kick = true, .first_half_kick_and_drift = true};
      if (drift)  // and the next step's first half kick and drift, while the particles are at hand
        moved |= passes::particle_pass<sums_kick_and_drift, in_lanes>(p, begin, end, &entries, 0.5 * dt, dt,
                                                                       config_.gravity, drift_list);
      else if (half_kick > 0.0)
        passes::particle_pass<sums_and_kick, in_lanes>(p, begin, end, &entries, half_kick, dt, config_.gravity, nullptr);
      else
        passes::particle_pass<sums, in_lanes>(p, begin, end, &entries, 0.0, dt, config_.gravity, nullptr);
    });
  });
  return moved;
}

passes::ParticleEntries Engine::particle_entries() const {
  const bool bonded = bond_law_ && bonds_.size() > 0, walled = law_ && !candidate_particle_.empty();
  return {pair_forces_.on_second.data(),
          pair_forces_.second_start.data(),
          bonded ? bond_forces_.on_second.data() : nullptr,
          bond_forces_.second_start.data(),
          walled ? candidate_result_.data() : nullptr,
          candidate_start_.data()};
}

void Engine::finish_force_pass(const ForcePassCounts& counts, double seconds) {
  const std::size_t nwalls = walls_.size();
  for (auto& wall : walls_) wall.force.setZero();
  if (law_ && !candidate_particle_.empty())
    for (std::size_t c = 0; c + 1 < chunk_start_.size(); ++c)  // chunks in turn: sums that do not depend on the threads
      for (std::size_t w = 0; w < nwalls; ++w) walls_[w].force -= chunk_wall_force_[c * nwalls + w];
  reduce_wall_forces();
  record_force_pass(counts, seconds);
}

void Engine::record_force_pass(const ForcePassCounts& counts, double seconds) {
  stats_.wall_touching = counts.wall_touching;
  stats_.pairs_touching = counts.touching;
  stats_.bonds_broken += counts.broken;
  stats_.bonds += counts.bond_seconds;
  stats_.walls += counts.wall_seconds;
  stats_.pairs += seconds - counts.wall_seconds;
}

std::size_t Engine::wall_contacts_of(std::size_t begin, std::size_t end, WallScratch& scratch,
                                         Vec3* wall_force) {
  const ParticleStore& p = particles_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  scratch.contacts.clear();
  scratch.candidate.clear();
  for (std::size_t s = begin; s < end; ++s) {
    const std::size_t k = candidate_of_slot_[s];
    const std::size_t i = static_cast<std::size_t>(candidate_particle_[k]);
    const std::size_t w = static_cast<std::size_t>(candidate_wall_[k]);
    double* h = hs > 0 ? &wall_history_[w][i * hs] : nullptr;
    const auto hit = walls_[w].hit(p.position[i], p.radius[i]);
    if (!hit) {
      candidate_result_[s] = ContactResult{};
      if (h) std::fill(h, h + hs, 0.0);  // separated: forget the history
      continue;
    }
    scratch.contacts.push_back(WallContact{static_cast<Index>(i), hit->normal, hit->overlap, walls_[w].velocity,
                                           materials_.pair_index(p.material[i], walls_[w].material), h});
    scratch.candidate.push_back(s);
  }
  const std::size_t count = scratch.contacts.size();
  scratch.results.resize(count);
  if (count > 0) {
    WallBlock block{&p, scratch.contacts.data(), count, scratch.results.data(), config_.timestep};
    law_->wall_contacts(block);
  }
  std::fill(wall_force, wall_force + walls_.size(), Vec3::Zero());
  for (std::size_t c = 0; c < count; ++c) {
    candidate_result_[scratch.candidate[c]] = scratch.results[c];
    const std::size_t w = static_cast<std::size_t>(candidate_wall_[candidate_of_slot_[scratch.candidate[c]]]);
    wall_force[w] += scratch.results[c].force;
  }
  return count;
}

}  // namespace firn::detail
