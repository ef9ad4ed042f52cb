#pragma once
// How the threads of a team share a pass over chunks of work.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace firn {

/// Chunks [0, count) of a pass, shared by a team of threads: thread t first takes its own share
/// [count t / nt, count (t + 1) / nt) in order, then what is left of the others' shares from the
/// ends their owners come to last. A thread keeps its own particles step after step, so their
/// data stay in its caches (a plain dynamic schedule, chunks in turn to whichever thread is free,
/// was measured slower: docs/benchmarks-history.md), while a thread slowed by another tenant of its core does
/// less of the work instead of holding up the others at the next barrier.
///
/// Even threads go through their shares from the front, odd ones from the back, so two
/// neighbouring threads end (or start) a pass at the chunks where their particles meet, and a
/// chunk one takes from the other lies beside its own range, not at the far end of the other's,
/// whose data would then cross between the cores and back (measured: docs/benchmarks-history.md).
/// Which thread computes a chunk does not change its results: each chunk writes its own.
class ChunkQueue {
 public:
  /// Sets up `count` chunks for a team of `threads`: before the team starts (not thread-safe).
  void reset(std::size_t count, int threads) {
    if (threads != threads_) {
      shares_ = std::make_unique<Share[]>(static_cast<std::size_t>(threads));
      threads_ = threads;
    }
    const auto nt = static_cast<std::uint64_t>(threads);
    for (std::uint64_t t = 0; t < nt; ++t)
      shares_[t].front_back.store(pack(count * t / nt, count * (t + 1) / nt), std::memory_order_relaxed);
  }

  /// Calls body(c) for each chunk c the calling thread gets, until none is left; every thread of
  /// the team calls it, `thread` being its index (a team smaller than reset()'s gets all chunks done).
  template <class Body>
  void run(int thread, const Body& body) {
    if (thread < threads_) {
      for (std::size_t c; take(shares_[static_cast<std::size_t>(thread)], forward(thread), c);) body(c);
    }
    for (int k = 1; k <= threads_; ++k) {
      const int owner = (thread + k) % threads_;
      Share& other = shares_[static_cast<std::size_t>(owner)];
      for (std::size_t c; take(other, !forward(owner), c);) body(c);
    }
  }

 private:
  // A share's next chunk from the front and its end, in one word so one compare-and-swap takes a chunk.
  struct alignas(64) Share {
    std::atomic<std::uint64_t> front_back{0};
  };
  static bool forward(int thread) { return thread % 2 == 0; }
  static std::uint64_t pack(std::uint64_t front, std::uint64_t back) { return front << 32 | back; }

  static bool take(Share& s, bool from_front, std::size_t& chunk) {
    std::uint64_t v = s.front_back.load(std::memory_order_acquire);
    for (;;) {
      const std::uint64_t front = v >> 32, back = v & 0xffffffffu;
      if (front >= back) return false;
      const std::uint64_t next = from_front ? pack(front + 1, back) : pack(front, back - 1);
      if (s.front_back.compare_exchange_weak(v, next, std::memory_order_acq_rel)) {
        chunk = static_cast<std::size_t>(from_front ? front : back - 1);
        return true;
      }
    }
  }

  std::unique_ptr<Share[]> shares_;
  int threads_ = 0;
};

}  // namespace firn
