#pragma once
// Adaptive 3D Gaussian expansion (GS-SLAM): new Gaussians are seeded from a keyframe's
// back-projected depth only where the current map does not explain the keyframe. A pixel is
// "fine" (skipped) unless it has valid observed depth and weight > 0 and
//   - the render is a hole: accumulated opacity O < min_alpha, or
//   - the observed surface is in front of the rendered one: D* < D / O - depth_error_m
//     (D / O is the rendered expected depth), or
//   - the depths agree (|D* - D / O| <= depth_error_m) but the colour does not:
//     1/3 sum_c |C_c - C*_c| > color_error.

#include <cstdint>
#include <opencv2/core.hpp>

#include "core/map/gaussian_map.hpp"
#include "core/mapping/depth_seeding.hpp"
#include "core/mapping/keyframe.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

struct ExpansionThresholds {
  float min_alpha = 0.5f;       ///< rendered opacity below this is a hole
  float depth_error_m = 0.05f;  ///< observed surface this far in front of the render is new, m
  float color_error = 0.3f;     ///< mean |colour error| that seeds where depths agree
};

/// skip [H, W] CV_8UC1: 255 where the full-frame `render` of the map at the keyframe pose
/// explains `frame` (see above) or `mask` ([H, W] CV_32FC1, M_expand) is 0, 0 where new
/// Gaussians should be seeded. Returns the number of pixels left to seed (0-valued pixels with
/// valid depth and mask > 0).
int64_t expansion_skip_mask(const raster::RenderOutput& render, const ProcessedFrame& frame,
                            const cv::Mat& mask, const ExpansionThresholds& thresholds,
                            cv::Mat& skip);

/// Edge-preserving smoothing of a depth image for seeding: a 5x5 bilateral filter on inverse depth
/// (spatial sigma 2 px, range sigma sigma_inv_m in 1/m) over valid pixels; holes (0) stay holes
/// and give nothing to their neighbours. A plane is linear in inverse depth across the image, so
/// it comes out unchanged away from its border. out [H, W] CV_32FC1. With stride > 1 only the
/// pixels seeding reads are filtered (the grid x, y = stride / 2 + k stride, and there only where
/// the pixel or one of its 4 grid neighbours seeds: skip 0, or any when skip is empty); the others
/// keep their input depth. On a later keyframe few pixels seed, so this costs a few percent of
/// filtering the whole image, and the values seeding reads are the same.
void smooth_depth_for_seeding(const cv::Mat& depth_m, double sigma_inv_m, cv::Mat& out,
                              int stride = 1, const cv::Mat& skip = cv::Mat());

/// Seeds Gaussians from the keyframe's depth at its pose where skip is 0 (empty skip = all
/// pixels); pixels masked in keyframe.expand_mask() (< 0.5) never seed. With smoothing_inv_m > 0
/// the depth is first smoothed edge-preservingly (bilateral filter on inverse depth with that range
/// sigma, 1/m), so seeds do not freeze the sensor's noise into the map. Returns the number added;
/// their created_frame is the keyframe id.
int64_t seed_keyframe(const Keyframe& keyframe, const DepthSeedingConfig& seeding,
                      const cv::Mat& skip, GaussianMap& map, double smoothing_inv_m = 0.0);

/// Seeds the holes that have no observed depth (sensor shadows, range limits, the border that
/// depth registration leaves), so the map covers the whole image and renders its colour there:
/// at pixels without valid depth, with expand_mask() > 0, where the render (null = empty map) has
/// opacity below min_alpha, Gaussians are placed at the depth of the nearest valid pixel of
/// the same row (rows without valid depth are left alone). Their depth is a guess: the depth
/// loss never sees them, and a later keyframe that observes the surface re-seeds it (a surface
/// in front) or prunes them (free space). Returns the number added.
int64_t seed_missing_depth(const Keyframe& keyframe, const DepthSeedingConfig& seeding,
                           const raster::RenderOutput* render, float min_alpha, GaussianMap& map);

}  // namespace splatmap
