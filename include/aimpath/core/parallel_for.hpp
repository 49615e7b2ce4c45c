// The stages' one way of running a loop on several threads.
#pragma once

#include <algorithm>
#include <cstddef>

namespace aimpath {

namespace detail {
/// Calls chunk(context, k) for every k in [0, num_chunks), on up to `threads` threads
/// (this one included; 0 = std::thread::hardware_concurrency()), each taking the next k
/// from an atomic counter; returns when all are done. No more threads than chunks are
/// started; when no more can be started, the chunks are shared among those that did.
void run_chunks(std::size_t num_chunks, unsigned threads, void (*chunk)(const void*, std::size_t),
                const void* context);
}  // namespace detail

/// Runs body(i) for every i in [0, n) on up to `threads` threads (this one included; 0 =
/// the hardware's concurrency), handing out chunks of `chunk` (> 0) consecutive indices
/// one at a time: consecutive items share cache lines within a chunk, and a slow chunk
/// never holds the other threads up. body must not throw. Threads are started for the
/// call and joined before it returns.
template <class Body>
void parallel_for(std::size_t n, unsigned threads, std::size_t chunk, const Body& body) {
  struct Context {
    const Body* body;
    std::size_t n, chunk;
  };
  const Context context{&body, n, chunk};
  const auto run = [](const void* c, std::size_t k) {
    const Context& x = *static_cast<const Context*>(c);
    const std::size_t end = std::min(x.n, (k + 1) * x.chunk);
    for (std::size_t i = k * x.chunk; i < end; ++i) (*x.body)(i);
  };
  detail::run_chunks((n + chunk - 1) / chunk, threads, run, &context);
}

}  // namespace aimpath
