// parallel_for visits every index exactly once, whatever the threads and the chunk (n not a
// multiple of it, fewer items than threads, none), on as many threads as asked and no more
// than there are chunks; 0 threads is the hardware's concurrency.
#include "aimpath/core/parallel_for.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace aimpath {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  for (const std::size_t n : {0u, 1u, 7u, 256u, 1000u, 4097u})
    for (const unsigned threads : {0u, 1u, 2u, 3u, 8u})
      for (const std::size_t chunk : {1u, 3u, 256u, 5000u}) {
        std::vector<std::atomic<int>> seen(n);
        parallel_for(n, threads, chunk, [&](std::size_t i) { seen[i].fetch_add(1); });
        for (std::size_t i = 0; i < n; ++i)
          ASSERT_EQ(seen[i].load(), 1) << "n " << n << " threads " << threads << " chunk " << chunk << " i " << i;
      }
}

TEST(ParallelFor, UsesTheThreadsAskedAtMostOnePerChunk) {
  const auto threads_used = [](std::size_t n, unsigned threads, std::size_t chunk) {
    std::mutex m;
    std::set<std::thread::id> ids;
    std::atomic<int> waiting{0};
    parallel_for(n, threads, chunk, [&](std::size_t i) {
      if (i % chunk == 0) {
        // the first item of each chunk waits a little for the others to start
        waiting.fetch_add(1);
        for (int k = 0; k < 2000 && waiting.load() < static_cast<int>(threads); ++k) std::this_thread::yield();
      }
      const std::lock_guard lock(m);
      ids.insert(std::this_thread::get_id());
    });
    return ids;
  };
  EXPECT_EQ(threads_used(100, 1, 10).size(), 1u);
  EXPECT_EQ(*threads_used(100, 1, 10).begin(), std::this_thread::get_id());  // the caller's
  EXPECT_EQ(threads_used(5, 4, 10).size(), 1u);  // one chunk: one thread
  EXPECT_LE(threads_used(100, 3, 10).size(), 3u);
  EXPECT_GE(threads_used(100, 3, 10).size(), 1u);
  EXPECT_LE(threads_used(100, 0, 10).size(), std::max(1u, std::thread::hardware_concurrency()));
}

TEST(ParallelFor, ResultsIndependentOfThreads) {
  std::vector<double> one(10000), two(10000);
  const auto f = [](std::size_t i) { return static_cast<double>(i) * 0.5 + 1.0 / (1.0 + static_cast<double>(i)); };
  parallel_for(one.size(), 1, 128, [&](std::size_t i) { one[i] = f(i); });
  parallel_for(two.size(), 2, 128, [&](std::size_t i) { two[i] = f(i); });
  EXPECT_EQ(one, two);
}

}  // namespace
}  // namespace aimpath
