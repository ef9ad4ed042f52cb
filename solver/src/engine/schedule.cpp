// The production step's schedule over the threads: the particles cut into chunks of about equal
// work, the passes' queues, and advance(), which runs several steps in one parallel region.
#include "distributed.hpp"
#include "internal.hpp"

#include "../particle_passes.hpp"
#include <algorithm>
#include <exception>

namespace firn::detail {

namespace {
// The particle passes of the production step (phases 7, 9 and 1 of step.cpp, fused per chunk).
constexpr passes::ParticlePhases first_half_kick_and_drift{.first_half_kick_and_drift = true};
constexpr passes::ParticlePhases second_half_kick{.second_half_kick = true};
constexpr passes::ParticlePhases second_half_kick_then_first{.second_half_kick = true, .first_half_kick_and_drift = true};
}  // namespace

void Engine::split_into_chunks() {
  const std::size_t n = particles_.size();
  const auto& pairs = pair_forces_.first_start;
  const auto& bonds = bond_forces_.first_start;
  const bool indexed = pairs.size() == n + 1 && bonds.size() == n + 1;
  // The work of particles [0, i): their pairs and bonds as first, and themselves.
  const auto work_before = [&](std::size_t i) { return i + (indexed ? pairs[i] + bonds[i] : 0); };
  const std::size_t total = work_before(n);
  const std::size_t chunks = std::max<std::size_t>(1, (total + work_per_chunk - 1) / work_per_chunk);
  chunk_start_.assign(1, 0);
  for (std::size_t c = 1; c < chunks; ++c) {
    std::size_t lo = chunk_start_.back(), hi = n;  // the first particle with work_before >= total c / chunks
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (work_before(mid) < total * c / chunks) lo = mid + 1; else hi = mid;
    }
    chunk_start_.push_back(lo);
  }
  chunk_start_.push_back(n);
  // Chunk c's writers: the chunks whose pairs or bonds have a second particle in c (they write its
  // entries and read its positions and velocities) are among chunk_writers_from_[c] .. c, since a
  // pair's first particle comes before its second.
  const std::size_t count = chunk_start_.size() - 1;
  chunk_writers_from_.resize(count);
  std::vector<std::size_t> chunk_of(n);
  for (std::size_t c = 0; c < count; ++c) {
    chunk_writers_from_[c] = c;
    std::fill(chunk_of.begin() + static_cast<std::ptrdiff_t>(chunk_start_[c]),
              chunk_of.begin() + static_cast<std::ptrdiff_t>(chunk_start_[c + 1]), c);
  }
  const auto note_writers = [&](const std::vector<Index>& first, const std::vector<Index>& second) {
    for (std::size_t k = 0; k < first.size(); ++k) {
      std::size_t& from = chunk_writers_from_[chunk_of[static_cast<std::size_t>(second[k])]];
      from = std::min(from, chunk_of[static_cast<std::size_t>(first[k])]);
    }
  };
  if (indexed) {
    note_writers(neighbors_.first, neighbors_.second);
    note_writers(bonds_.first, bonds_.second);
  } else {
    chunk_writers_from_.assign(count, 0);  // not indexed yet: every chunk before
  }
  if (queues_->stamps != count) {
    queues_->pairs_done = std::make_unique<PassQueues::Stamp[]>(count);
    queues_->stamps = count;
  }
}

void Engine::share_force_pass() {
  chunk_wall_force_.resize((chunk_start_.size() - 1) * walls_.size());
  queues_->pairs.reset(chunk_start_.size() - 1, threads_);
  queues_->sums[0].reset(chunk_start_.size() - 1, threads_);
}

std::int64_t Engine::advance(std::int64_t most) {
  // Particles added since (a callback feeding a heap) are checked like the first ones:
  // the time step, the skin, their contacts.
  if (!prepared_ || particles_.size() != prepared_particles_) prepare();
  ParticleStore& p = particles_;
  const std::size_t n = p.size();
  const double dt = config_.timestep, half = 0.5 * dt;
  // The phases of step.cpp (numbered there), run as passes over chunks of particles, fused where
  // a chunk's data are at hand, several steps in one parallel region (| is a barrier, -> a chunk's
  // wait for its writers' stamps):
  //
  //   before the region   2 walls and tools move; 1 the first half kick and drift (drift pass);
  //                       distributed: | 1b the halo (thread 0) |, and one step a region
  //   without tools       | 3 trigger | 4-6 pairs, bonds, walls (pairs_pass) -> 7 sums, 9 second
  //                       half kick, 1 the next step's first half kick and drift (sums_pass)
  //   with tools          | 3 | 4-6 | 7 (sums_pass) then 8 (tool_pass_in_team, its own barriers) |
  //                       9 and the next 1 (kick pass)
  //   thread 0, between   10 end of step, 2 walls and tools move (next_step)
  //   after the region    3 a rebuild and its force pass (compute_forces), 10, 11 (between_steps)
  //
  // The region ends at a rebuild (phase 3 found one due) and at a watchdog step.
  const std::int64_t to_watchdog = energy_sample_every - step_ % energy_sample_every;
  // A distributed run exchanges its halo after each drift: one step a region.
  const std::int64_t steps = dist_ ? 1 : std::min({most, to_watchdog, steps_to_insertion()});
  const bool tool_step = !tools_.empty();
  const double second_kick = tool_step ? 0.0 : half;
  const NeighborList* list = neighbors_.built_for(p) ? &neighbors_ : nullptr;
  // Walls and tools move first: they do not depend on the particles, and whether one moved
  // far enough to need a new list is then known before the forces.
  bool wall_moved_far = move_walls_and_tools();
  if (chunk_start_.empty() || chunk_start_.back() != n) split_into_chunks();  // particles added since the last index
  const std::size_t chunks = chunk_start_.size() - 1;
  share_force_pass();
  queues_->drift.reset(chunks, threads_);
  queues_->threads_past_pairs.store(0, std::memory_order_relaxed);
  const std::uint64_t stamp_base = queues_->next_stamp;  // the stamps of this call's steps: stamp_base + s
  queues_->next_stamp += static_cast<std::uint64_t>(steps);
  // Written during one step and read after the next barrier, so every thread takes the same
  // decision: `moved` rotates through three flags. The master clears the one two steps ahead: with
  // no barrier between a step's pairs and sums, a thread may set the next step's flag before the
  // master is past this step's barrier.
  int moved[3] = {0, 0, 0};
  std::int64_t rebuild_at = -1;  // the step (of this call) that left the region for a rebuild
  ForcePassCounts counts;
  // Thread 0's clock: the particle passes (kicks, drift, sums) count as integrate, the pairs,
  // bonds and walls as finish_force_pass says.
  auto particles_since = Clock::now(), forces_since = particles_since;
  TeamBarrier& barrier = queues_->barrier;
  double force_seconds = 0.0;
  // Thread 0, while the others finish the step's last pass: step s ends, step s + 1 begins.
  // What thread 0 runs between steps can fail: a tool's velocity is a scene's function (a Lua
  // error, a value that is not finite). An exception must not leave a parallel region, so it is
  // kept here, every thread leaves the loop at the next barrier, and it is thrown after the region.
  std::exception_ptr failure;
  const auto next_step = [&] {
    try {
      end_step();
      wall_moved_far = move_walls_and_tools();
    } catch (...) {
      failure = std::current_exception();
    }
    queues_->pairs.reset(chunks, threads_);
  };
#pragma omp parallel num_threads(threads_)
  {
    const int t = thread_id();
    const int team = static_cast<int>(team_size());
    bool moved_mine = false;
    queues_->drift.run(t, [&](std::size_t c) {
      const std::size_t begin = chunk_start_[c], end = chunk_start_[c + 1];
      passes::run([&](auto in_lanes) FIRN_LAMBDA_INLINE {
        moved_mine |= passes::particle_pass<first_half_kick_and_drift, in_lanes>(p, begin, end, nullptr, half, dt,
                                                                                 config_.gravity, list);
      });
    });
    for (std::int64_t s = 0;; ++s) {
      if (moved_mine) {
#pragma omp atomic
        moved[s % 3] |= 1;
      }
      barrier.wait(team);
      // Every thread sees the same flags here. After it the master sets up what the threads use
      // only after the next one (which waits for the master): the `moved` flag two steps ahead
      // (last read after the previous barrier) and the next step's sums queue (last used in the
      // step before this one).
      if (t == 0) {
        forces_since = Clock::now();
        stats_.integrate += seconds_between(particles_since, forces_since);
      }
      if (failure) break;
      if (dist_) {  // 1b, the halo phase (MPI from the thread that started it), and the ranks' decision
        if (t == 0) {
          try {
            moved[s % 3] = halo_phase(moved[s % 3] != 0);
          } catch (...) {
            failure = std::current_exception();
          }
        }
        barrier.wait(team);
        if (failure) break;
      }
      if (wall_moved_far || moved[s % 3] || !list) {
        if (t == 0) rebuild_at = s;
        break;
      }
      if (t == 0) {
        moved[(s + 2) % 3] = 0;
        queues_->sums[(s + 1) % 2].reset(chunks, threads_);  // the next step's (last used in the one before)
        if (tool_step) queues_->kick.reset(chunks, threads_);
      }
      const std::uint64_t stamp = stamp_base + static_cast<std::uint64_t>(s);
      // Without tools the sums follow the pairs chunk by chunk (sums_pass); with tools, whose pass
      // needs every sum, after a barrier.
      pairs_pass(/*advance_bonds=*/true, /*reset_forces=*/false, counts, tool_step ? 0 : stamp);
      if (tool_step) barrier.wait(team);
      const bool last = s + 1 == steps;
      if (t == 0) {
        particles_since = Clock::now();
        force_seconds = seconds_between(forces_since, particles_since);
      }
      if (!tool_step) {
        moved_mine = sums_pass(queues_->sums[s % 2], second_kick, list, /*drift=*/!last, stamp);
        if (last) break;
        if (t == 0) {
          // The step's counts, wall sums and pairs queue are complete once every thread is past its pairs.
          wait_until([&] { return queues_->threads_past_pairs.load(std::memory_order_acquire) == team; });
          queues_->threads_past_pairs.store(0, std::memory_order_relaxed);
          finish_force_pass(counts, force_seconds);
          counts = ForcePassCounts{};
          next_step();
        }
        continue;
      }
      sums_pass(queues_->sums[s % 2], /*half_kick=*/0.0, /*drift_list=*/nullptr, /*drift=*/false);
      if (t == 0) {
        finish_force_pass(counts, force_seconds);
        counts = ForcePassCounts{};
      }
      const auto tools_since = Clock::now();  // (the tool pass waits for every thread's sums)
      if (t == 0) stats_.integrate += seconds_between(particles_since, tools_since);
      tool_pass_in_team();
      if (t == 0) {
        particles_since = Clock::now();
        stats_.tools += seconds_between(tools_since, particles_since);
      }
      moved_mine = false;
      queues_->kick.run(t, [&](std::size_t c) {
        const std::size_t begin = chunk_start_[c], end = chunk_start_[c + 1];
        passes::run([&](auto in_lanes) FIRN_LAMBDA_INLINE {
          if (last)
            passes::particle_pass<second_half_kick, in_lanes>(p, begin, end, nullptr, half, dt, config_.gravity, list);
          else
            moved_mine |= passes::particle_pass<second_half_kick_then_first, in_lanes>(p, begin, end, nullptr, half, dt,
                                                                                      config_.gravity, list);
        });
      });
      if (last) break;
      if (t == 0) next_step();
    }
  }
  if (failure) std::rethrow_exception(failure);
  std::int64_t done = steps;
  if (rebuild_at >= 0) {
    rebuild_neighbors(choose_skin(/*rebuilding=*/true));
    compute_forces(/*advance_bonds=*/true, second_kick);
    done = rebuild_at + 1;
  } else {
    stats_.integrate += seconds_since(particles_since);
    if (!tool_step) finish_force_pass(counts, force_seconds);  // a step with tools did it in the region
  }
  if (tool_step && rebuild_at >= 0) {  // the forces of compute_forces, with the tools': no kick yet
    const auto tk = Clock::now();
    const std::size_t kept = p.size();  // the rebuild may have removed particles
#pragma omp parallel for schedule(static) num_threads(threads_) if (kept >= parallel_kick_particles)
    for (std::size_t i = 0; i < kept; ++i)
      passes::second_half_kick(p, i, half);
    stats_.integrate += seconds_since(tk);
  }
  end_step();
  // advance() ends at every energy_sample_every-th step, so the watchdogs see the same steps
  // as the reference step's.
  between_steps(/*rebuilt=*/rebuild_at >= 0);
  return done;
}

}  // namespace firn::detail
