#pragma once
// A small, fast, deterministic pipeline configuration for tests (no time budgets).

#include "core/pipeline/slam_pipeline.hpp"

namespace splatmap::test {

inline PipelineConfig fast_pipeline_config(int width = 160) {
  PipelineConfig c;
  c.processing.width = width;
  c.tracking.budget_ms = 0.0;  // iteration counts only: deterministic
  c.tracking.fine.half_res_iterations = 2;
  c.tracking.fine.max_iterations = 2;
  c.mapping.budget_ms = 0.0;
  c.mapping.max_iterations = 8;
  c.tracking_threads = 2;
  c.mapping_threads = 2;
  return c;
}

}  // namespace splatmap::test
