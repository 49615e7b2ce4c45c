#include "aimpath/core/parallel_for.hpp"

#include <algorithm>
#include <atomic>
#include <system_error>
#include <thread>
#include <vector>

namespace aimpath::detail {

void run_chunks(std::size_t num_chunks, unsigned threads, void (*chunk)(const void*, std::size_t),
                const void* context) {
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1, std::memory_order_relaxed);
      if (k >= num_chunks) return;
      chunk(context, k);
    }
  };
  std::size_t workers = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  workers = std::min(workers, std::max<std::size_t>(1, num_chunks));
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  try {
    for (std::size_t k = 1; k < workers; ++k) pool.emplace_back(work);
  } catch (const std::system_error&) {
    // No more threads to be had: the chunks are shared out among those that started.
  }
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace aimpath::detail
