#pragma once
// Where core's data-parallel loops run. Core owns no threads: the service makes the threads (a
// pool, service/runtime/thread_pool.hpp) and passes an Executor into the stages that have loops
// (Rasterizer, Tracker, Mapper, Adam, pruning, compaction); a stage given none runs on the
// calling thread. Work is split into concurrency() contiguous chunks, so chunk boundaries, and
// thus any per-chunk reduction order, depend only on the inputs and concurrency(): results are
// the same whichever thread ran a chunk, and the same on serial(n) as on n threads.

#include <algorithm>
#include <atomic>
#include <cstdint>

namespace splatmap {

class Executor {
 public:
  using Task = void (*)(void* ctx, int chunk);

  virtual ~Executor() = default;
  /// How many chunks a loop is split into (the number of threads that run them at once).
  virtual int concurrency() const = 0;
  /// Calls task(ctx, c) for every c in [0, chunks), chunks <= concurrency(), and returns when all
  /// have returned. Not reentrant: a task must not call back into the same Executor.
  virtual void run(int chunks, Task task, void* ctx) = 0;
};

/// Runs every chunk on the calling thread, one after another. concurrency() is `chunks`, so a
/// loop split for n threads gives bit-identical results here (determinism tests use this).
class SerialExecutor final : public Executor {
 public:
  explicit SerialExecutor(int chunks = 1) : chunks_(std::max(chunks, 1)) {}
  int concurrency() const override { return chunks_; }
  void run(int chunks, Task task, void* ctx) override {
    for (int c = 0; c < chunks; ++c) task(ctx, c);
  }

 private:
  int chunks_;
};

/// The executor of a stage that was given none: one chunk, on the calling thread (stateless).
inline Executor& serial() {
  static SerialExecutor executor;
  return executor;
}

/// Forwards to another executor, which its owner may change while no loop runs on it: the
/// service lends a pipeline side both cores once the other side has stopped (the final
/// refinement). Stages sized by concurrency() at construction must grow per call.
class ExecutorRef final : public Executor {
 public:
  explicit ExecutorRef(Executor& target) : target_(&target) {}
  void retarget(Executor& target) { target_ = &target; }
  int concurrency() const override { return target_->concurrency(); }
  void run(int chunks, Task task, void* ctx) override { target_->run(chunks, task, ctx); }

 private:
  Executor* target_;
};

/// Calls fn(begin, end, chunk) on [0, n) split in at most ex.concurrency() contiguous chunks.
template <class Fn>
void for_chunks(Executor& ex, int64_t n, Fn&& fn) {
  const int chunks =
      static_cast<int>(std::clamp<int64_t>(ex.concurrency(), 1, std::max<int64_t>(n, 1)));
  if (chunks == 1) {
    fn(int64_t{0}, n, 0);
    return;
  }
  struct Ctx {
    Fn& fn;
    int64_t n;
    int chunks;
  } ctx{fn, n, chunks};
  ex.run(
      chunks,
      [](void* p, int c) {
        auto& x = *static_cast<Ctx*>(p);
        x.fn(x.n * c / x.chunks, x.n * (c + 1) / x.chunks, c);
      },
      &ctx);
}

/// Calls fn(i) for every i in [0, n).
template <class Fn>
void parallel_for(Executor& ex, int64_t n, Fn&& fn) {
  for_chunks(ex, n, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) fn(i);
  });
}

/// Calls fn(item, worker) for every item in [0, n), handing items out as threads become free, so
/// a slow or busy core does not hold the others up. Only for items whose results do not depend on
/// which thread ran them (worker in [0, ex.concurrency()) is for scratch only).
template <class Fn>
void for_each_dynamic(Executor& ex, int64_t n, Fn&& fn) {
  std::atomic<int64_t> next{0};
  for_chunks(ex, ex.concurrency(), [&](int64_t, int64_t, int worker) {
    for (int64_t i = next.fetch_add(1, std::memory_order_relaxed); i < n;
         i = next.fetch_add(1, std::memory_order_relaxed)) {
      fn(i, worker);
    }
  });
}

/// Calls fn(i) for every i in [0, n), in blocks of `block` indices handed out dynamically.
template <class Fn>
void for_each_blocked(Executor& ex, int64_t n, int64_t block, Fn&& fn) {
  for_each_dynamic(ex, (n + block - 1) / block, [&](int64_t b, int) {
    for (int64_t i = b * block, e = std::min(n, i + block); i < e; ++i) fn(i);
  });
}

}  // namespace splatmap
