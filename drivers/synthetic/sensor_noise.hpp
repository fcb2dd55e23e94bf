#pragma once
// Kinect-like sensor model applied to a clean synthetic render.

#include <cstdint>
#include <opencv2/core.hpp>

#include "drivers/synthetic/synthetic_config.hpp"

namespace splatmap::synthetic {

/// Axial depth noise std-dev at depth z_m (Nguyen, Izadi, Lovell 2012, Eq. 6).
double kinect_axial_sigma_m(double z_m);

/// Turns a clean render into a measurement, deterministically from (config.seed, frame_index):
/// axial noise with kinect_axial_sigma_m(z) (approximately Gaussian, bounded at 3.5 sigma),
/// optional disparity quantisation, holes (depth 0) at depth discontinuities, grazing angles,
/// beyond config.max_range_m and in random round blobs, and colour noise.
/// clean_depth_m, cos_incidence: [H, W] CV_32FC1 from the ray caster; depth_m: [H, W] CV_32FC1
/// output (may not alias clean_depth_m); rgb: [H, W] CV_8UC3, changed in place.
void apply_sensor_noise(const SyntheticConfig& config, int64_t frame_index,
                        const cv::Mat& clean_depth_m, const cv::Mat& cos_incidence,
                        cv::Mat& depth_m, cv::Mat& rgb);

}  // namespace splatmap::synthetic
