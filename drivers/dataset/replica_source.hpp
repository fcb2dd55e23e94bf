#pragma once
// Replica scenes in the NICE-SLAM layout as a FrameSource:
//   <scene>/results/frame000000.jpg   colour
//   <scene>/results/depth000000.png   16-bit depth, `scale` units per metre
//   <scene>/traj.txt                  one camera-to-world 4x4 matrix per line, 16 numbers row-major
//   cam_params.json                   {"camera": {"w", "h", "fx", "fy", "cx", "cy", "scale"}},
//                                     in the scene folder or its parent (where NICE-SLAM keeps it)
// traj.txt is the frame index: frame i is line i, stamped t = i / rate_hz.

#include <filesystem>
#include <memory>
#include <vector>

#include "core/geometry/se3.hpp"
#include "drivers/dataset/image_decode.hpp"
#include "drivers/frame_source.hpp"

namespace splatmap {

struct ReplicaConfig {
  /// Scene folder (holds results/ and traj.txt).
  std::filesystem::path path{};
  /// Frame rate used to stamp frames (t = index / rate_hz), Hz.
  double rate_hz = 30.0;

  /// Checks the fields; the error names the field and its bound.
  Status validate() const;
};

class ReplicaSource : public FrameSource {
 public:
  /// Reads traj.txt and cam_params.json; errors for a missing folder or malformed files.
  static Result<std::unique_ptr<ReplicaSource>> open(const ReplicaConfig& config);

  ReadResult next(RgbdFrame& frame) override;
  const SourceInfo& info() const override { return info_; }

 private:
  ReplicaSource() = default;

  std::filesystem::path results_;
  std::vector<SE3> T_w_c_;  // ground truth per frame
  double depth_scale_ = 0.0;
  double rate_hz_ = 0.0;
  SourceInfo info_;
  size_t next_frame_ = 0;
  ImageLoader loader_;
};

}  // namespace splatmap
