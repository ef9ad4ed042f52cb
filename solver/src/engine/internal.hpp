#pragma once
// What the files of the engine share: clocks, the threads' helpers, the chunk and size
// thresholds, and the passes' queues.
#include "engine.hpp"

#include "../chunk_queue.hpp"
#include "../team_barrier.hpp"

#include <atomic>
#include <chrono>
#include <memory>
#include <numeric>

#ifdef FIRN_WITH_OPENMP
#include <omp.h>
#endif

namespace firn::detail {

using Clock = std::chrono::steady_clock;
inline double seconds_between(Clock::time_point t0, Clock::time_point t1) { return std::chrono::duration<double>(t1 - t0).count(); }
inline double seconds_since(Clock::time_point t0) { return seconds_between(t0, Clock::now()); }

/// Groups items by the particle each belongs to: particle i's slots are start[i] .. start[i + 1],
/// and (when asked) item k's slot is slot[k], each particle's items kept in item order.
inline void group_by_particle(std::size_t particles, const std::vector<Index>& owner, std::vector<std::size_t>& start,
                       std::vector<std::size_t>* slot = nullptr) {
  start.assign(particles + 1, 0);
  for (Index i : owner) ++start[static_cast<std::size_t>(i) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  if (!slot) return;
  slot->resize(owner.size());
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < owner.size(); ++k) (*slot)[k] = fill[static_cast<std::size_t>(owner[k])]++;
}

inline int thread_count() {
#ifdef FIRN_WITH_OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}
inline int thread_id() {
#ifdef FIRN_WITH_OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// Threads in the calling parallel region (1 outside one).
inline std::size_t team_size() {
#ifdef FIRN_WITH_OPENMP
  return static_cast<std::size_t>(omp_get_num_threads());
#else
  return 1;
#endif
}

// The passes of a step are cut into chunks of a fixed size, shared by the threads through a
// ChunkQueue each (chunk_queue.hpp): since the chunks do not depend on the number of threads,
// neither do the results. The particle passes (drift, pairs and bonds as first, sums) share one
// set of chunks, so a thread that does a particle's pairs also drifts it and sums its forces:
// its data stay in that thread's caches (chunks of pairs cut apart from chunks of particles moved
// particles between threads from pass to pass, each a transfer between cores: docs/benchmarks-history.md).
constexpr std::size_t work_per_chunk = 1024;  // listed pairs + bonds + particles
// Below these sizes a loop runs on one thread: waking the others for a parallel region costs
// more than the loop (the tool pass and the kick after a
// rebuild, outside Engine::advance's region), and sharing the law's tool contacts costs a
// block's setup per thread.
constexpr std::size_t parallel_tool_candidates = 256;  // spheres near a tool: the mesh searches
constexpr std::size_t parallel_tool_contacts = 4096;   // the contact law on them
constexpr std::size_t parallel_kick_particles = 32768; // the second half kick
// The automatic skin (config skin 0), in units of the largest radius: where it starts (no motion
// seen yet), and its bounds. Below the least, rebuilds would come too often for a model of their
// cost to hold. The most is the start, the skin every scene had before it was automatic: a larger
// one would also let a sphere jump farther in one step before check_state stops the run.
constexpr double auto_skin_start = 0.3, auto_skin_least = 0.02, auto_skin_most = auto_skin_start;
// How often (in steps, a multiple of energy_sample_every) a list that has lasted is reviewed for a
// smaller skin: a packing at rest lists pairs it will not touch for thousands of steps.
constexpr std::int64_t skin_review_every = 1000;

inline std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  if (a > b) std::swap(a, b);
  return static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint64_t>(b);
}

/// The chunk queues of a step's passes (drift, then the force pass's pairs, bonds and walls, and its sums).
struct Engine::PassQueues {
  ChunkQueue drift, pairs;
  ChunkQueue sums[2];  ///< alternate steps' (Engine::advance sets one up while the threads may still use the other)
  ChunkQueue kick;     ///< a step with tools: the second half kick after the tool pass, and the next drift
  TeamBarrier barrier;  ///< between the passes of advance()'s steps (it remembers when the cores were wanted)
  /// A step without tools has no barrier between its pairs and its sums: a chunk's sums wait
  /// only for the pairs of the chunks that write its entries or read its particles (its
  /// `writers`), each marked done with the step's stamp.
  struct alignas(64) Stamp {
    std::atomic<std::uint64_t> value{0};
  };
  std::unique_ptr<Stamp[]> pairs_done;
  std::size_t stamps = 0;
  std::uint64_t next_stamp = 1;  ///< the stamp of advance()'s next step (thread 0 counts)
  alignas(64) std::atomic<int> threads_past_pairs{0};  ///< threads whose pairs (and counts) are done
};

}  // namespace firn::detail
