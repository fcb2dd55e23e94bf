#pragma once
// The service's worker threads for core's data-parallel loops (core/common/executor.hpp). One pool
// per pipeline side (tracking, mapping), made by whoever runs the pipeline and kept for its life:
// core stages start no threads. Chunk c runs on worker c (chunk 0 on the calling thread). Between
// loops the workers spin briefly (the loops of one render follow each other within microseconds),
// then sleep on a condition variable; the caller waits for the last chunk the same way.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "core/common/executor.hpp"
#include "core/pipeline/slam_pipeline.hpp"

namespace splatmap {

class ThreadPool final : public Executor {
 public:
  /// Starts threads - 1 workers (none for threads <= 1).
  explicit ThreadPool(int threads);
  ~ThreadPool() override;
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int concurrency() const override { return threads_; }
  void run(int chunks, Task task, void* ctx) override;

 private:
  void worker_loop(int index);

  const int threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;  // a new task, or stop
  std::condition_variable done_;  // the last worker finished its chunk
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  Task task_ = nullptr;  // guarded by mutex_, with ctx_, chunks_, stop_
  void* ctx_ = nullptr;
  int chunks_ = 0;
  bool stop_ = false;
};

/// The two pools a SlamPipeline runs on, sized by its config's tracking_threads and
/// mapping_threads. Must outlive the pipeline. The mapping side runs on `mapping_side`, which
/// lend_mapping() points at another executor (e.g. a pool of both sides' threads once tracking
/// has stopped, for the final refinement) until return_mapping(); call either only while no
/// mapping runs.
struct PipelinePools {
  explicit PipelinePools(const PipelineConfig& config)
      : tracking(config.tracking_threads), mapping(config.mapping_threads) {}
  PipelineExecutors executors() { return {&tracking, &mapping_side}; }
  void lend_mapping(Executor& ex) { mapping_side.retarget(ex); }
  void return_mapping() { mapping_side.retarget(mapping); }

  ThreadPool tracking;
  ThreadPool mapping;
  ExecutorRef mapping_side{mapping};
};

struct FinalRefineResult {
  int iterations = 0;
  double seconds = 0.0;
};

/// SlamPipeline::final_refine (arguments as there) with the mapping side lent `ex` for the call
/// (e.g. a pool of both sides' threads: tracking has stopped). Returns iterations and seconds.
FinalRefineResult final_refine_on(Executor& ex, PipelinePools& pools, SlamPipeline& pipeline,
                                  const std::atomic<bool>& stop, int iterations = -1,
                                  const std::function<void()>& on_step = {});

}  // namespace splatmap
