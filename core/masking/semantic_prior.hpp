#pragma once
// Built-in semantic priors M_sem computed from the frame itself (masking_config.hpp): an ONNX
// segmentation model through OpenCV DNN, or OpenCV's HOG people detector. A recording's masks
// arrive as the frame's own mask and need no code here; bus masks come from the daemon's
// BusMaskPrior (service/bus/mask_inbox.hpp).
//
// ONNX contract: input 1 x 3 x H x W float RGB in [0, 1] at the processing resolution; output
// 1 x 1 x h x w (or 1 x h x w) per-pixel probability that the pixel is dynamic, resized to
// H x W (bilinear); above masking.onnx_threshold = dynamic. A fully convolutional model takes
// any H x W.

#include <memory>
#include <opencv2/core.hpp>

#include "core/common/status.hpp"
#include "core/frame/processed_frame.hpp"
#include "core/masking/masking_config.hpp"

namespace splatmap {

class SemanticPrior {
 public:
  virtual ~SemanticPrior() = default;
  /// Writes M_sem of `frame` (rgb used) to static_mask: [H, W] CV_32FC1, 1 static, 0 dynamic.
  /// An error (e.g. the model's output has the wrong shape) leaves static_mask all ones.
  virtual Status compute(const ProcessedFrame& frame, cv::Mat& static_mask) = 0;
  virtual const char* name() const = 0;
};

/// The prior of config.semantic: null for none and recording. Fails when the ONNX model
/// cannot be loaded (the message names masking.semantic and the file), and for bus (the daemon
/// makes that one: service/bus/mask_inbox.hpp).
Result<std::unique_ptr<SemanticPrior>> make_semantic_prior(const MaskingConfig& config);

}  // namespace splatmap
