#pragma once
// A barrier for the threads of one parallel region, for the steps' passes.
#include <sched.h>

#include <atomic>
#include <chrono>
#include <cstdint>

namespace firn {

/// How long a waiting thread spins before it yields (a few microseconds): most arrivals at a
/// barrier come within a chunk's time of each other.
inline constexpr int spin_tries = 200;

/// Spins (with the CPU's pause hint) until ready() or `spins` tries are spent; returns ready().
template <class Ready>
bool spin_until(const Ready& ready, int spins) {
  for (int k = 0; k < spins; ++k) {
    if (ready()) return true;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  return ready();
}

/// Spins until ready() (as long as TeamBarrier does), then gives the core away between tries:
/// the thread waited for may be off its core when a machine runs more threads than it has cores.
template <class Ready>
void wait_until(const Ready& ready) {
  if (spin_until(ready, spin_tries)) return;
  while (!ready()) sched_yield();
}

/// Where the threads of a team wait for each other between two passes of a step. A thread that
/// arrives early spins for a moment, then yields its core in a loop, and only then sleeps.
/// Why not OpenMP's barrier: with passive waiting (firn's default, so that threads do not starve
/// each other on a shared machine) a waiting thread sleeps at once, and on a virtual machine a
/// sleeping vCPU takes tens to hundreds of microseconds to wake, often longer than the pass
/// that follows: the awake thread did the whole pass alone in about half the steps measured.
/// Yielding keeps the vCPU awake while no other task wants it and gives it away when one does.
class TeamBarrier {
 public:
  /// Waits until all `team` threads of the region have called it (each with the same team).
  void wait(int team) {
    const std::uint32_t generation = generation_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == static_cast<std::uint32_t>(team)) {
      arrived_.store(0, std::memory_order_relaxed);
      generation_.fetch_add(1, std::memory_order_release);
      generation_.notify_all();
      return;
    }
    const auto passed = [&] { return generation_.load(std::memory_order_acquire) != generation; };
    if (spin_until(passed, spin_tries)) return;
    using Clock = std::chrono::steady_clock;
    auto now = Clock::now();
    if (now >= yield_again_.load(std::memory_order_relaxed)) {
      const auto until = now + yield_for;
      while (now < until) {
        if (passed()) return;
        sched_yield();
        const auto before = now;
        now = Clock::now();
        // A yield that took long ran another task: the core is wanted, so sleep and let the
        // other thread's wake-up preempt that task, for a while.
        if (now - before > busy_yield) {
          yield_again_.store(now + without_yielding, std::memory_order_relaxed);
          break;
        }
      }
    }
    while (!passed()) generation_.wait(generation, std::memory_order_acquire);
  }

 private:
  static constexpr std::chrono::microseconds yield_for{2000};
  static constexpr std::chrono::microseconds busy_yield{50};
  static constexpr std::chrono::milliseconds without_yielding{100};
  std::atomic<std::chrono::steady_clock::time_point> yield_again_{};
  alignas(64) std::atomic<std::uint32_t> arrived_{0};
  alignas(64) std::atomic<std::uint32_t> generation_{0};
};

}  // namespace firn
