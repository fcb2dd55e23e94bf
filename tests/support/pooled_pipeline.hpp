#pragma once
// A SlamPipeline with its own pools (the config's tracking_threads and mapping_threads), made the
// way the service makes them (service/runtime/thread_pool.hpp). Link splatmap_runtime.

#include <memory>
#include <utility>

#include "core/pipeline/slam_pipeline.hpp"
#include "service/runtime/thread_pool.hpp"

namespace splatmap::test {

/// Holds the pools so they are made before, and outlive, the pipeline (base-from-member).
struct PoolsHolder {
  explicit PoolsHolder(const PipelineConfig& config) : pools(config) {}
  PipelinePools pools;
};

class PooledPipeline : private PoolsHolder, public SlamPipeline {
 public:
  explicit PooledPipeline(const PipelineConfig& config,
                          std::unique_ptr<SemanticPrior> prior = nullptr)
      : PoolsHolder(config), SlamPipeline(config, pools.executors(), std::move(prior)) {}
  using PoolsHolder::pools;  // e.g. to lend the mapping side a larger pool
};

}  // namespace splatmap::test
