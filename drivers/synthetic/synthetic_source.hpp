#pragma once
// The embedded default source: a procedural textured room rendered by ray casting along a smooth
// hand-held-like trajectory, with ground truth on every frame. Needs no camera and no files, and
// is the fixture of the tracking, mapping and dynamic-masking tests. Same config => same bytes.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "drivers/frame_source.hpp"
#include "drivers/synthetic/ray_caster.hpp"
#include "drivers/synthetic/scene.hpp"
#include "drivers/synthetic/synthetic_config.hpp"

namespace splatmap {

class SyntheticSource : public FrameSource {
 public:
  /// `config` must validate() (checked: the service reports bad config before building sources).
  /// Builds the scene's textures once, here.
  explicit SyntheticSource(const SyntheticConfig& config);

  /// Frame i at t_s = i / rate_hz and T_w_c_gt = pose_at(t_s), with sensor noise when
  /// config.depth_noise; kEnd after num_frames frames.
  ReadResult next(RgbdFrame& frame) override;
  const SourceInfo& info() const override { return info_; }
  const SyntheticConfig& config() const { return config_; }

  /// Renders the noise-free scene seen from any T_w_c inside the room (checked), with the person
  /// (if moving_object) where it is at t_s: sets rgb, depth_m, mask (empty without
  /// moving_object), camera, t_s, T_w_c_gt; leaves index. Reuses the frame's buffers. Const and
  /// free of shared state, so threads may render concurrently.
  void render(const SE3& T_w_c, double t_s, RgbdFrame& out) const;

  /// Ground-truth camera pose T_w_c of the trajectory at t_s.
  static SE3 pose_at(double t_s);
  /// World centre of the person's box at t_s (whether or not moving_object is on).
  Eigen::Vector3d person_center_at(double t_s) const;
  /// The static scene and its textures.
  const synthetic::Scene& scene() const { return scene_; }

 private:
  void render_frame(const SE3& T_w_c, double t_s, RgbdFrame& out, cv::Mat* cos_incidence) const;

  SyntheticConfig config_;
  SourceInfo info_;
  synthetic::Scene scene_;
  synthetic::RayCaster caster_;
  int64_t next_index_ = 0;
  cv::Mat clean_depth_m_;  // [H, W] CV_32FC1 scratch of the noise model, reused
  cv::Mat cos_incidence_;  // [H, W] CV_32FC1 scratch of the noise model, reused
};

}  // namespace splatmap
