#pragma once
// A frame at the processing resolution, as tracking and mapping consume it: float colour and
// intensity, validated depth and a per-pixel weight mask (the input dynamic-object masking
// plugs into; all ones when nothing is masked).

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "core/common/status.hpp"
#include "core/frame/rgbd_frame.hpp"

namespace splatmap {

struct ProcessingConfig {
  int width = 320;           ///< processing width, px (height keeps the aspect); 0 = input size
  double min_depth_m = 0.1;  ///< depth below this is invalid, metres
  double max_depth_m = 5.0;  ///< depth beyond this is invalid, metres

  /// Checks the fields; the error names the field and its bound.
  Status validate() const;
};

struct ProcessedFrame {
  int64_t index = 0;
  double t_s = 0.0;
  PinholeCamera camera;    ///< intrinsics at the processing resolution, no distortion
  cv::Mat rgb;             ///< [H, W] CV_32FC3 RGB in [0, 1]
  cv::Mat gray;            ///< [H, W] CV_32FC1 intensity in [0, 1] (0.299 R + 0.587 G + 0.114 B)
  cv::Mat depth_m;         ///< [H, W] CV_32FC1 metres; 0 = invalid (out of range, NaN, hole)
  cv::Mat weight;          ///< [H, W] CV_32FC1 in [0, 1]: the semantic prior M'_sem, 0 = dynamic
                           ///< (prepare_frame: frame.mask non-zero; SlamPipeline then applies
                           ///< masking.semantic and the dilation, dynamic_masks.hpp)
  cv::Mat reference_mask;  ///< [H, W] CV_32FC1 ground-truth static mask, when the source has
                           ///< masks and the prior is not them (mask IoU); else empty
  cv::Mat no_data;         ///< [H, W] CV_8UC1 255 where a block had a no-data source pixel
                           ///< (RgbdFrame::no_data; SlamPipeline zeroes weight there); empty =
                           ///< every pixel sensed
  std::optional<SE3> T_w_c_gt;

  int width() const { return rgb.cols; }
  int height() const { return rgb.rows; }
  /// Deep copy (the cv::Mat members of a copy-constructed frame share pixels).
  ProcessedFrame clone() const;
};

/// Downscales (colour: the mean of each source block; depth: per block, the mean of the valid
/// samples when they lie on one surface, else the nearest one, so depth is never blended across
/// edges; weight 0 where any sample of the block is masked) and converts `frame` into `out`,
/// reusing out's buffers when sizes match, so a frame of the same size allocates nothing.
/// `frame` must pass validate_frame().
void prepare_frame(const RgbdFrame& frame, const ProcessingConfig& config, ProcessedFrame& out);

/// Converts back to an RgbdFrame (8-bit colour; mask = weight < 0.5), e.g. for depth seeding.
RgbdFrame to_rgbd_frame(const ProcessedFrame& frame);

}  // namespace splatmap
