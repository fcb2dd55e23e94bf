#pragma once
// DynaLite-GS decoupled masks (Alg. 1, Eqs. 2-7 and 13). Every mask is [H, W] CV_32FC1 at the
// processing resolution, 1 = static (used), 0 = dynamic (ignored).
//   M'_sem   = 1 - ((1 - M_sem) (+) K)                       semantic prior, dilated (Eq. 2)
//   M_vis(t) = [O > t], O the opacity of the render tracking made at the frame's prediction
//   M_geo    = geometric depth consistency over the keyframe window (Eqs. 3-5, below)
//   M_track  = M'_sem . M_vis(tau_track)                     tracking (Eq. 6)
//   M_expand = M'_sem . M_geo*                               where expansion may seed
//   M_map    = M'_sem . M_vis(tau_map) . M_geo*              the window's mapping loss (Eq. 7)
//   M_back   = M'_sem . M_vis(tau_map)                       the backtracking loss (Eq. 13)
// with M_geo* = 1 when the circuit breaker trips (dynamic fraction of M_geo > tau_break), else
// M_geo. The tracker applies M_vis(tau_track) where each point lands in its model render (the
// coarse stage associates only model pixels with opacity >= tracking.model_min_alpha), so
// frame.weight carries M'_sem to it. Expansion takes no visibility mask: it seeds exactly where
// the map is thin. Without decoupling (ablation) every stage takes M_track.
//
// Geometric consistency, corrected from the paper. Eq. 3 unprojects pixel u of frame k with the
// *rendered* depth D_k(u); a person the map does not hold yet renders as the background there,
// so the warped background agrees with the reference frames and the person is never flagged.
// The observed depth D_k^GT(u) is what must be checked, so it is unprojected here. Eq. 4's
// |residual| also flags a static point that a reference frame sees occluded (the reference
// observes something nearer, e.g. the person standing in front of the wall in that frame),
// which would keep revealed background out of the map forever. Here a reference votes "static"
// when |z_j - D_j| < tau_geo, "dynamic" only when it sees through the point
// (D_j > z_j + tau_geo: the point was not there), and abstains when it sees something nearer,
// has no depth there or does not see the point. Union strategy (Eq. 5): a pixel is dynamic
// when no reference votes static and at least one votes dynamic; a pixel no reference can check
// (e.g. newly seen) stays static.

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>

#include "core/frame/processed_frame.hpp"
#include "core/geometry/se3.hpp"
#include "core/masking/masking_config.hpp"

namespace splatmap {

/// Eq. 2: out = 1 - dilate(1 - static_mask) with a (2 radius + 1)^2 square (radius 0: a copy).
/// out may be static_mask.
void dilate_dynamic(const cv::Mat& static_mask, int radius_px, cv::Mat& out);

/// out = [alpha > tau] as 0/1 CV_32FC1.
void visibility_mask(const cv::Mat& alpha, double tau, cv::Mat& out);

/// A reference view of the geometric check: its observed depth and pose.
struct DepthView {
  const ProcessedFrame* frame = nullptr;
  SE3 T_w_c;
};

/// Eqs. 3-5 as corrected above: out[u] = 0 where the observed depth of `frame` at T_w_c is
/// contradicted by the references, else 1. Returns the number of dynamic pixels.
int64_t geometric_mask(const ProcessedFrame& frame, const SE3& T_w_c,
                       std::span<const DepthView> references, double tau_geo_m, cv::Mat& out);

/// What make_keyframe_masks decided.
struct KeyframeMasks {
  cv::Mat expand;                           ///< M_expand
  cv::Mat map;                              ///< M_map
  cv::Mat back;                             ///< M_back
  double geometric_dynamic_fraction = 0.0;  ///< r_dyn of M_geo (before the breaker)
  bool breaker_tripped = false;             ///< r_dyn > tau_break: M_geo was not used
  double masked_fraction = 0.0;  ///< valid-depth pixels with M_map = 0, over valid-depth pixels
};

/// The keyframe's masks from its prior (frame.weight = M'_sem), the tracking render's opacity
/// (`alpha`, empty = none: M_vis = 1) and the window references. With `config.enabled` false
/// every mask is all ones but 0 where frame.no_data is set (enabled, frame.weight carries it).
void make_keyframe_masks(const ProcessedFrame& frame, const SE3& T_w_c, const cv::Mat& alpha,
                         std::span<const DepthView> references, double tau_track,
                         const MaskingConfig& config, KeyframeMasks& out);

/// Intersection over union of the dynamic regions (value < 0.5) of two masks of one size;
/// NaN when both are empty.
double dynamic_iou(const cv::Mat& a, const cv::Mat& b);

}  // namespace splatmap
