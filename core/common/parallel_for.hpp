#pragma once
// Data-parallel loop for core stages. The thread count comes from the caller's config; there is no
// global pool. Work is split into `num_threads` contiguous chunks, so chunk boundaries (and thus
// any per-chunk reduction order) depend only on the inputs: results are deterministic.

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

/// Calls fn(i) for every i in [0, n).
template <class Fn>
void parallel_for(int64_t n, int num_threads, Fn&& fn) {
  parallel_for_chunks(n, num_threads, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) fn(i);
  });
}

}  // namespace splatmap
