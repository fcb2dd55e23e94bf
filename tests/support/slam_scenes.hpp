#pragma once
// Fixtures for tracking and mapping tests: synthetic frames at the processing resolution and a
// Gaussian map seeded from ground-truth depth (header-only; link splatmap_drivers).

#include <vector>

#include "core/frame/processed_frame.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/mapping/depth_seeding.hpp"
#include "drivers/synthetic/synthetic_source.hpp"

namespace splatmap::test {

/// The synthetic room at 640x480, noise-free unless `noise`.
inline SyntheticSource make_synthetic(bool noise = false, int num_frames = 300) {
  SyntheticConfig config;
  config.num_frames = num_frames;
  config.depth_noise = noise;
  return SyntheticSource(config);
}

/// Synthetic frame rendered at T_w_c (time t_s), prepared at `processing.width`.
inline ProcessedFrame synthetic_frame(const SyntheticSource& source, const SE3& T_w_c, double t_s,
                                      const ProcessingConfig& processing = {}) {
  RgbdFrame raw;
  source.render(T_w_c, t_s, raw);
  ProcessedFrame out;
  prepare_frame(raw, processing, out);
  return out;
}

/// A map seeded from the ground-truth depth of each frame (at its ground-truth pose).
inline GaussianMap seeded_map(const std::vector<ProcessedFrame>& frames, int pixel_stride = 2) {
  GaussianMap map;
  DepthSeedingConfig seeding;
  seeding.pixel_stride = pixel_stride;
  seeding.scale_factor = 0.5;
  for (const ProcessedFrame& f : frames) {
    seed_gaussians_from_depth(to_rgbd_frame(f), *f.T_w_c_gt, seeding, f.index, map);
  }
  return map;
}

}  // namespace splatmap::test
