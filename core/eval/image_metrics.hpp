#pragma once
// Photometric image quality: PSNR and SSIM of two colour images on [0, 1] (8-bit values / 255),
// optionally restricted to the pixels where a CV_8UC1 mask is non-zero (note: the opposite sense
// of RgbdFrame::mask, whose non-zero pixels are excluded). The channel order does not matter.

#include <opencv2/core.hpp>

#include "core/common/status.hpp"

namespace splatmap {

/// PSNR = 10 log10(1 / MSE) in dB, MSE over the masked pixels and all channels. Returns +inf when
/// the images are equal on those pixels. a, b: [H, W] CV_8UC3; mask: empty (all pixels) or
/// [H, W] CV_8UC1. Fails for mismatched sizes or types, or a mask with no pixel set.
Result<double> compute_psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());

/// SSIM of Wang et al. 2004 (11x11 Gaussian window, sigma 1.5, C1 = 0.01^2, C2 = 0.03^2 on
/// [0, 1]), per channel, averaged over channels and over the masked pixels of the SSIM map. The
/// local statistics use every pixel of the window (masked or not); borders are reflected
/// (OpenCV BORDER_REFLECT_101). Same inputs and failures as compute_psnr; 1 for equal images.
Result<double> compute_ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());

/// [H, W] CV_8UC1 mask, 255 where depth_m is finite and > 0, else 0. depth_m: [H, W] CV_32FC1.
cv::Mat valid_depth_mask(const cv::Mat& depth_m);

}  // namespace splatmap
