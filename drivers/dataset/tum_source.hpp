#pragma once
// TUM RGB-D folders as a FrameSource. The layout (rgb.txt, depth.txt or associations.txt,
// groundtruth.txt, rgb/ and depth/ images) is also used by Bonn RGB-D, 7-Scenes and ICL-NUIM
// conversions. Optional: camera.yaml (intrinsics, depth_factor) and mask/ (per-frame CV_8UC1
// masks named after the colour file's stem, .png).

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/trajectory/trajectory.hpp"
#include "drivers/dataset/image_decode.hpp"
#include "drivers/dataset/tum_index.hpp"
#include "drivers/frame_source.hpp"

namespace splatmap {

struct TumConfig {
  /// Dataset folder.
  std::filesystem::path path{};
  /// Largest |t_rgb - t_depth| when pairing rgb.txt with depth.txt, seconds.
  double max_dt_s = 0.02;
  /// Depth PNG units per metre; unset: camera.yaml's depth_factor if given, else 5000 (TUM).
  std::optional<double> depth_factor{};
  /// "auto": camera.yaml in the folder, else the preset named by a "freiburg1/2/3" folder name;
  /// "fr1", "fr2", "fr3": TUM's published intrinsics. Ignored when `camera` is set.
  std::string intrinsics = "auto";
  /// Explicit intrinsics from the caller (e.g. the command line); overrides `intrinsics`.
  std::optional<PinholeCamera> camera{};
  /// Remove lens distortion (colour bilinear, depth and mask nearest) when the camera has any;
  /// frames then carry the undistorted camera.
  bool undistort = true;

  /// Checks the fields; the error names the field and its bound.
  Status validate() const;
};

/// Frames come in index-file order. A frame is skipped (with its ErrorCode) when its colour
/// timestamp is not after the last delivered frame's, when it has no depth partner, or when one
/// of its images is missing, unreadable, corrupt, of the wrong size or (depth) not 16-bit.
class TumSource : public FrameSource {
 public:
  /// Reads the folder's index, camera and ground truth; errors for a missing folder, missing or
  /// malformed index files and bad configuration.
  static Result<std::unique_ptr<TumSource>> open(const TumConfig& config);

  ReadResult next(RgbdFrame& frame) override;
  const SourceInfo& info() const override { return info_; }

 private:
  TumSource() = default;
  /// Loads colour, depth and mask of `entry` into `frame` (undistorted if configured).
  Status load_images(const TumEntry& entry, RgbdFrame& frame);

  std::filesystem::path root_;
  std::vector<TumEntry> entries_;
  Trajectory ground_truth_;  // sorted by time
  double depth_factor_ = 0.0;
  PinholeCamera file_camera_;  // intrinsics of the files (may have distortion)
  std::optional<Undistorter> undistorter_;
  bool has_masks_ = false;
  SourceInfo info_;

  size_t next_entry_ = 0;
  std::optional<double> last_t_s_;  // colour time of the last delivered frame
  ImageLoader loader_;
  cv::Mat rgb_raw_, depth_raw_, mask_raw_;  // before undistortion
};

}  // namespace splatmap
