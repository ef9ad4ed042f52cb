// ChunkQueue (solver/src/chunk_queue.hpp): how a team of threads shares the chunks of a pass.
#include "chunk_queue.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <numeric>
#include <thread>
#include <vector>

using firn::ChunkQueue;

namespace {

std::vector<std::size_t> taken_by(ChunkQueue& queue, int thread) {
  std::vector<std::size_t> chunks;
  queue.run(thread, [&](std::size_t c) { chunks.push_back(c); });
  return chunks;
}

std::vector<std::size_t> range(std::size_t first, std::size_t end, bool forward) {
  std::vector<std::size_t> r(end - first);
  std::iota(r.begin(), r.end(), first);
  if (!forward) std::reverse(r.begin(), r.end());
  return r;
}

std::vector<std::size_t> joined(std::vector<std::size_t> a, const std::vector<std::size_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

TEST_CASE("a thread takes its own share in order, then the rest of the others' from the ends they reach last",
          "[chunks]") {
  ChunkQueue queue;
  SECTION("thread 0 first: its share front to back, then thread 1's from the front, where 1 ends") {
    queue.reset(10, 2);
    CHECK(taken_by(queue, 0) == joined(range(0, 5, true), range(5, 10, true)));
    CHECK(taken_by(queue, 1).empty());
  }
  SECTION("thread 1 first: its share back to front, then thread 0's from the back, where 0 ends") {
    queue.reset(10, 2);
    CHECK(taken_by(queue, 1) == joined(range(5, 10, false), range(0, 5, false)));
    CHECK(taken_by(queue, 0).empty());
  }
  SECTION("three threads: thread 2 goes forward like thread 0, and takes 0's rest before 1's") {
    queue.reset(9, 3);
    CHECK(taken_by(queue, 2) == joined(joined(range(6, 9, true), range(0, 3, false)), range(3, 6, true)));
  }
  SECTION("a team smaller than the queue's still gets every chunk done") {
    queue.reset(7, 4);
    std::vector<std::size_t> all = taken_by(queue, 0);
    std::sort(all.begin(), all.end());
    CHECK(all == range(0, 7, true));
  }
  SECTION("fewer chunks than threads") {
    queue.reset(1, 2);
    CHECK(taken_by(queue, 1) == std::vector<std::size_t>{0});
    CHECK(taken_by(queue, 0).empty());
  }
}

TEST_CASE("threads that share a queue do every chunk exactly once", "[chunks]") {
  for (int threads : {2, 3, 4}) {
    for (std::size_t count : {std::size_t{1}, std::size_t{7}, std::size_t{64}, std::size_t{1000}}) {
      ChunkQueue queue;
      queue.reset(count, threads);
      std::vector<std::atomic<int>> done(count);
      std::vector<std::thread> team;
      for (int t = 0; t < threads; ++t)
        team.emplace_back([&, t] { queue.run(t, [&](std::size_t c) { done[c].fetch_add(1); }); });
      for (auto& member : team) member.join();
      INFO(threads << " threads, " << count << " chunks");
      CHECK(std::all_of(done.begin(), done.end(), [](const std::atomic<int>& n) { return n.load() == 1; }));
    }
  }
}
