#pragma once
// Mapper's private state (mapper.cpp, mapper_edits.cpp): the optimiser and the scratch buffers of
// its stages. Not part of the interface: only the Mapper's own sources include it.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/mapping/gaussian_adam.hpp"
#include "core/mapping/mapper.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

struct Mapper::Optimizer {
  GaussianAdam adam;
  raster::RenderGradients grads;
  std::vector<float> v_color;   // [H, W, 3] dL/dC
  std::vector<float> v_depth;   // [H, W] dL/dD
  std::vector<float> v_alpha;   // [H, W] dL/dO
  std::vector<int32_t> pixels;  // optimisation pixel subset (pixel_stride > 1)
  std::vector<uint8_t> active;  // [N] Gaussians visible in the last optimisation render
  std::vector<uint8_t> keep;    // [N] pruning scratch
  std::vector<uint32_t> votes;  // [N] pruning scratch
  cv::Mat skip;                 // [H, W] expansion skip mask
  // Backtracking scratch.
  raster::RenderGradients back_grads;
  std::vector<size_t> history_ids;      // K_rand of this keyframe
  size_t history_next = 0;              // the next of history_ids to use
  std::vector<int32_t> history_pixels;  // strided subset of a history view
  int history_phase = 0;
  ProcessedFrame history_frame;
  int pixel_phase = 0;             // phase of the next strided optimisation render
  double mean_iteration_ms = 0.0;  // estimate from earlier calls, 0 = none yet
  double forward_ms = 0.0;         // last full forward render time (expansion)
};

}  // namespace splatmap
