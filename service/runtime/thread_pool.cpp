#include "service/runtime/thread_pool.hpp"

#include <algorithm>
#include <chrono>

namespace splatmap {
namespace {

/// Loads of an atomic a thread makes before it sleeps: about 20-50 us, longer than the gap
/// between two loops of one render, far shorter than a scheduler tick.
constexpr int kSpinIterations = 20000;

template <class Pred>
bool spin_until(Pred&& ready) {
  for (int i = 0; i < kSpinIterations; ++i) {
    if (ready()) return true;
  }
  return false;
}

}  // namespace

ThreadPool::ThreadPool(int threads) : threads_(std::max(threads, 1)) {
  workers_.reserve(static_cast<size_t>(threads_ - 1));
  for (int w = 1; w < threads_; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run(int chunks, Task task, void* ctx) {
  if (workers_.empty() || chunks <= 1) {
    for (int c = 0; c < chunks; ++c) task(ctx, c);
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    task_ = task;
    ctx_ = ctx;
    chunks_ = chunks;
    pending_.store(threads_ - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  task(ctx, 0);
  auto finished = [this] { return pending_.load(std::memory_order_acquire) == 0; };
  if (spin_until(finished)) return;
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, finished);
}

void ThreadPool::worker_loop(int index) {
  uint64_t seen = 0;
  for (;;) {
    spin_until([&] { return generation_.load(std::memory_order_acquire) != seen; });
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [&] { return stop_ || generation_.load(std::memory_order_acquire) != seen; });
    if (stop_) return;
    seen = generation_.load(std::memory_order_acquire);
    const Task task = task_;
    void* const ctx = ctx_;
    const int chunks = chunks_;
    lock.unlock();
    if (index < chunks) task(ctx, index);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      const std::lock_guard<std::mutex> done_lock(mutex_);
      done_.notify_one();
    }
  }
}

FinalRefineResult final_refine_on(Executor& ex, PipelinePools& pools, SlamPipeline& pipeline,
                                  const std::atomic<bool>& stop, int iterations,
                                  const std::function<void()>& on_step) {
  const auto t0 = std::chrono::steady_clock::now();
  pools.lend_mapping(ex);
  FinalRefineResult r;
  r.iterations = pipeline.final_refine(stop, iterations, on_step);
  pools.return_mapping();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace splatmap
