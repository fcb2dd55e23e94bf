#pragma once
// Shared fixtures of the mapping tests: synthetic keyframes at ground-truth poses and render
// metrics (opacity coverage, PSNR over valid-depth pixels).

#include <gtest/gtest.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/eval/image_metrics.hpp"
#include "core/mapping/mapper.hpp"
#include "core/mapping/mapping_loss.hpp"
#include "tests/support/slam_scenes.hpp"

namespace splatmap::test {

inline constexpr int kMapWidth = 160;  // processing width of the mapping tests, px

/// The noise-free synthetic room, built once per test binary.
inline const SyntheticSource& mapping_source() {
  static const SyntheticSource source = make_synthetic();
  return source;
}

/// Keyframe `id` rendered at T_w_c (ground truth), processing width kMapWidth.
inline Keyframe make_keyframe(int64_t id, const SE3& T_w_c, double t_s = 0.0) {
  ProcessingConfig processing;
  processing.width = kMapWidth;
  Keyframe kf;
  kf.id = id;
  kf.frame = synthetic_frame(mapping_source(), T_w_c, t_s, processing);
  kf.frame.index = id;
  kf.T_w_c = T_w_c;
  return kf;
}

/// Keyframe on the ground-truth trajectory at t_s.
inline Keyframe trajectory_keyframe(int64_t id, double t_s) {
  return make_keyframe(id, SyntheticSource::pose_at(t_s), t_s);
}

/// Deterministic mapper settings for tests: no time budget, few iterations.
inline MapperConfig test_mapper_config(int iterations = 10) {
  MapperConfig config;
  config.budget_ms = 0.0;
  config.max_iterations = iterations;
  return config;
}

inline raster::RasterConfig test_raster_config() { return raster::RasterConfig{}; }

/// Full-frame render of `map` at the frame's camera and pose T_w_c.
inline const raster::RenderOutput& render_at(raster::Rasterizer& raster, const GaussianMap& map,
                                             const ProcessedFrame& frame, const SE3& T_w_c) {
  return raster.forward(map,
                        raster::RenderView{frame.camera, T_w_c.inverse(), Eigen::Vector3f::Zero()});
}

/// PSNR of the render against the frame's colour over its valid-depth pixels, dB.
inline double render_psnr(const raster::RenderOutput& render, const ProcessedFrame& frame) {
  cv::Mat rendered, observed;
  render_to_rgb8(render, rendered);
  frame.rgb.convertTo(observed, CV_8UC3, 255.0);
  const Result<double> psnr = compute_psnr(rendered, observed, valid_depth_mask(frame.depth_m));
  EXPECT_TRUE(psnr.ok());
  return psnr.ok() ? *psnr : 0.0;
}

/// Fraction of the pixels with valid depth (and, if `among` is given, among[p] != 0) whose
/// rendered opacity is at least min_alpha.
inline double opaque_fraction(const raster::RenderOutput& render, const ProcessedFrame& frame,
                              float min_alpha, const std::vector<uint8_t>* among = nullptr) {
  int64_t total = 0, opaque = 0;
  for (int y = 0; y < frame.height(); ++y) {
    for (int x = 0; x < frame.width(); ++x) {
      const int p = y * frame.width() + x;
      if (!(frame.depth_m.at<float>(y, x) > 0.0f)) continue;
      if (among != nullptr && (*among)[static_cast<size_t>(p)] == 0) continue;
      ++total;
      opaque += render.alpha[static_cast<size_t>(p)] >= min_alpha;
    }
  }
  return total > 0 ? static_cast<double>(opaque) / static_cast<double>(total) : 0.0;
}

}  // namespace splatmap::test
