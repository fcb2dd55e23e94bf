#pragma once
// Data-parallel rows for the synthetic source's renders (drivers may start threads; core may not:
// its loops run on an Executor the service gives, core/common/executor.hpp). Threads are started
// per call (one frame's render: tens of microseconds against milliseconds). Work is split into
// `num_threads` contiguous chunks, so the bytes rendered do not depend on the thread count.

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace splatmap {

/// Calls fn(begin, end, chunk_index) on [0, n) split in at most num_threads chunks.
/// Runs inline when num_threads <= 1 or n is small.
template <class Fn>
void parallel_for_chunks(int64_t n, int num_threads, Fn&& fn) {
  const int64_t chunks = std::clamp<int64_t>(num_threads, 1, std::max<int64_t>(n, 1));
  if (chunks == 1) {
    fn(int64_t{0}, n, 0);
    return;
  }
  std::vector<std::thread> workers;
  workers.reserve(static_cast<size_t>(chunks - 1));
  const auto bound = [&](int64_t c) { return n * c / chunks; };
  for (int64_t c = 1; c < chunks; ++c) {
    workers.emplace_back([&, c] { fn(bound(c), bound(c + 1), static_cast<int>(c)); });
  }
  fn(bound(0), bound(1), 0);
  for (auto& w : workers) w.join();
}

}  // namespace splatmap
