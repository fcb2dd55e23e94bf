#pragma once
// A small pool of worker threads owned by one object (e.g. a Rasterizer), for stages that run
// many short data-parallel loops per call, where starting threads per loop (parallel_for.hpp)
// costs tens of microseconds each time. Not global: each owner has its own pool. Work is split
// exactly as parallel_for_chunks() splits it (num_threads contiguous chunks, chunk c on worker c,
// chunk 0 on the calling thread), so per-chunk reductions stay deterministic.

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace splatmap {

class WorkerPool {
 public:
  /// Starts num_threads - 1 workers (none for num_threads <= 1).
  explicit WorkerPool(int num_threads) : num_threads_(std::max(num_threads, 1)) {
    for (int w = 1; w < num_threads_; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
  }
  ~WorkerPool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int num_threads() const { return num_threads_; }

  /// Calls fn(begin, end, chunk_index) on [0, n) split in at most num_threads() chunks; returns
  /// when all chunks are done. Not reentrant: fn must not call back into this pool.
  template <class Fn>
  void for_chunks(int64_t n, Fn&& fn) {
    const int chunks =
        static_cast<int>(std::clamp<int64_t>(num_threads_, 1, std::max<int64_t>(n, 1)));
    if (chunks == 1) {
      fn(int64_t{0}, n, 0);
      return;
    }
    auto body = [&fn](int64_t b, int64_t e, int c) { fn(b, e, c); };
    auto call = [](void* ctx, int64_t total, int count, int c) {
      (*static_cast<decltype(body)*>(ctx))(total * c / count, total * (c + 1) / count, c);
    };
    run(call, &body, n, chunks);
  }

  /// Calls fn(item, worker) for every item in [0, n), handing items to threads as they become
  /// free, so a slow or busy core does not hold the others up. Only for items whose results do
  /// not depend on which thread ran them (worker in [0, num_threads()) is for scratch only).
  template <class Fn>
  void for_each_dynamic(int64_t n, Fn&& fn) {
    std::atomic<int64_t> next{0};
    for_chunks(num_threads_, [&](int64_t, int64_t, int worker) {
      for (int64_t i = next.fetch_add(1, std::memory_order_relaxed); i < n;
           i = next.fetch_add(1, std::memory_order_relaxed)) {
        fn(i, worker);
      }
    });
  }

  /// Calls fn(i) for every i in [0, n), in blocks of `block` indices handed out dynamically.
  template <class Fn>
  void for_each_blocked(int64_t n, int64_t block, Fn&& fn) {
    for_each_dynamic((n + block - 1) / block, [&](int64_t b, int) {
      for (int64_t i = b * block, e = std::min(n, i + block); i < e; ++i) fn(i);
    });
  }

 private:
  using Task = void (*)(void* ctx, int64_t n, int chunks, int chunk);
  /// Spin iterations a worker waits for the next task before blocking (loops of one call follow
  /// each other within microseconds; between calls the workers sleep).
  static constexpr int kSpinIterations = 20000;

  void run(Task task, void* ctx, int64_t n, int chunks) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      task_ = task;
      ctx_ = ctx;
      n_ = n;
      chunks_ = chunks;
      pending_.store(num_threads_ - 1, std::memory_order_relaxed);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    task(ctx, n, chunks, 0);
    while (pending_.load(std::memory_order_acquire) > 0) std::this_thread::yield();
  }

  void worker_loop(int index) {
    uint64_t seen = 0;
    for (;;) {
      for (int i = 0; i < kSpinIterations && generation_.load(std::memory_order_acquire) == seen;
           ++i) {
      }
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock,
                 [&] { return stop_ || generation_.load(std::memory_order_acquire) != seen; });
      if (stop_) return;
      seen = generation_.load(std::memory_order_acquire);
      const Task task = task_;
      void* const ctx = ctx_;
      const int64_t n = n_;
      const int chunks = chunks_;
      lock.unlock();
      if (index < chunks) task(ctx, n, chunks, index);
      pending_.fetch_sub(1, std::memory_order_release);
    }
  }

  const int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  Task task_ = nullptr;  // guarded by mutex_, with ctx_, n_, chunks_
  void* ctx_ = nullptr;
  int64_t n_ = 0;
  int chunks_ = 0;
  bool stop_ = false;
};

}  // namespace splatmap
