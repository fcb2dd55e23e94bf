#pragma once
// Configuration of DynaLite masking (dynamic_masks.hpp) and stochastic backtracking
// (keyframe_history.hpp). Defaults follow DynaLite-GS (Sec. IV-A): tau_geo 0.15 m,
// tau_break 0.5, |K_rand| = 4, lambda_back = 1. tau_track is tracking.model_min_alpha (the
// opacity at which the tracker's model render counts as surface).

#include <cstdint>
#include <string>

#include "core/common/status.hpp"

namespace splatmap {

/// Where the semantic prior M_sem comes from.
enum class SemanticSource : uint8_t {
  kNone,       ///< no prior: M_sem = 1 (the geometric and visibility masks still apply)
  kRecording,  ///< the frame's own mask (a recording's mask/ folder, the LCM log's mask field)
  kOnnx,       ///< an ONNX segmentation model through OpenCV DNN (semantic_prior.hpp)
  kHog,        ///< OpenCV's HOG people detector, boxes as coarse masks (no model file)
  kBus,        ///< an external segmenter's masks from the bus (splatmapd only: mask_inbox.hpp)
};

struct MaskingConfig {
  bool enabled = true;  ///< false: no mask at all (every pixel static, semantic prior ignored)
  std::string semantic = "recording";  ///< M_sem: none, recording, bus, onnx:PATH or hog
  double onnx_threshold = 0.5;         ///< model output above this = dynamic, (0, 1)
  int dilation_px = 4;             ///< Eq. 2: square kernel of radius this, processing px (0 = off)
  double tau_map = 0.2;            ///< Eq. 7/13 visibility: render opacity above this, [0, 1)
  double tau_geo_m = 0.15;         ///< Eq. 5 depth consistency threshold, metres (> 0)
  double tau_break = 0.5;          ///< Eq. 7 circuit breaker: geometric mask off above this
                                   ///< dynamic fraction, (0, 1]
  bool geometric = true;           ///< Eq. 3-5 geometric mask over the keyframe window
  bool visibility = true;          ///< M_vis in the mapping and backtracking masks
  bool decoupled = true;           ///< false: every stage takes the tracking mask (ablation)
  int backtrack_keyframes = 4;     ///< |K_rand|, historical keyframes per mapping step (0 = off)
  double backtrack_weight = 1.0;   ///< lambda_back (Eq. 15), >= 0
  int history_size = 32;           ///< keyframes kept beyond the window (uniform sample), >= 0
  int backtrack_pixel_stride = 2;  ///< history views render every n-th pixel in x and y (>= 1)

  /// Checks the fields; the error names the field (prefix "masking.") and its bound.
  Status validate() const;
  /// The source named by `semantic` (kNone when it does not parse: validate() says why).
  SemanticSource semantic_source() const;
  /// The model file of semantic onnx:PATH (empty otherwise).
  std::string onnx_model() const;
};

}  // namespace splatmap
