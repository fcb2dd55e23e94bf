#include "core/eval/image_metrics.hpp"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace splatmap {
namespace {

constexpr double kInv255 = 1.0 / 255.0;  // 8-bit value to [0, 1]
// SSIM constants, Wang et al. 2004 Sec. III-C: window, C1 = (K1 L)^2, C2 = (K2 L)^2 with L = 1.
constexpr int kSsimWindow = 11;
constexpr double kSsimSigma = 1.5;
constexpr double kSsimK1 = 0.01;
constexpr double kSsimK2 = 0.03;
constexpr double kSsimC1 = kSsimK1 * kSsimK1;
constexpr double kSsimC2 = kSsimK2 * kSsimK2;
constexpr int kChannels = 3;
constexpr unsigned char kMaskOn = 255;

Status check_inputs(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  if (a.type() != CV_8UC3 || b.type() != CV_8UC3) {
    return Error{ErrorCode::kInvalidArgument, "images must be 8-bit with 3 channels"};
  }
  if (a.size() != b.size()) {
    return Error{ErrorCode::kWrongSize, "image sizes differ: " + std::to_string(a.cols) + "x" +
                                            std::to_string(a.rows) + " vs " +
                                            std::to_string(b.cols) + "x" + std::to_string(b.rows)};
  }
  if (mask.empty()) return std::nullopt;
  if (mask.type() != CV_8UC1 || mask.size() != a.size()) {
    return Error{ErrorCode::kWrongSize, "mask must be 8-bit single channel, image-sized"};
  }
  if (cv::countNonZero(mask) == 0) {
    return Error{ErrorCode::kInvalidArgument, "mask selects no pixel"};
  }
  return std::nullopt;
}

cv::Mat to_unit_double(const cv::Mat& image) {
  cv::Mat out;
  image.convertTo(out, CV_64FC3, kInv255);
  return out;
}

double channel_average(const cv::Scalar& per_channel) {
  return (per_channel[0] + per_channel[1] + per_channel[2]) / kChannels;
}

cv::Mat gaussian_window(const cv::Mat& image) {
  cv::Mat out;
  cv::GaussianBlur(image, out, cv::Size(kSsimWindow, kSsimWindow), kSsimSigma, kSsimSigma,
                   cv::BORDER_REFLECT_101);
  return out;
}

}  // namespace

Result<double> compute_psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  if (Status bad = check_inputs(a, b, mask)) return *bad;
  const cv::Mat diff = to_unit_double(a) - to_unit_double(b);
  const double mse = channel_average(cv::mean(diff.mul(diff), mask));
  if (mse == 0.0) return std::numeric_limits<double>::infinity();
  return -10.0 * std::log10(mse);
}

Result<double> compute_ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  if (Status bad = check_inputs(a, b, mask)) return *bad;
  const cv::Mat x = to_unit_double(a);
  const cv::Mat y = to_unit_double(b);
  const cv::Mat mu_x = gaussian_window(x);
  const cv::Mat mu_y = gaussian_window(y);
  const cv::Mat mu_xx = mu_x.mul(mu_x);
  const cv::Mat mu_yy = mu_y.mul(mu_y);
  const cv::Mat mu_xy = mu_x.mul(mu_y);
  const cv::Mat sigma_xx = gaussian_window(x.mul(x)) - mu_xx;
  const cv::Mat sigma_yy = gaussian_window(y.mul(y)) - mu_yy;
  const cv::Mat sigma_xy = gaussian_window(x.mul(y)) - mu_xy;
  // Wang et al. 2004 Eq. 13. Scalar::all, as Mat + double adds to channel 0 only (opencv#16739).
  const cv::Mat numerator =
      (2.0 * mu_xy + cv::Scalar::all(kSsimC1)).mul(2.0 * sigma_xy + cv::Scalar::all(kSsimC2));
  const cv::Mat denominator = (mu_xx + mu_yy + cv::Scalar::all(kSsimC1))
                                  .mul(sigma_xx + sigma_yy + cv::Scalar::all(kSsimC2));
  cv::Mat ssim_map;
  cv::divide(numerator, denominator, ssim_map);
  return channel_average(cv::mean(ssim_map, mask));
}

cv::Mat valid_depth_mask(const cv::Mat& depth_m) {
  SPLATMAP_CHECK(depth_m.type() == CV_32FC1, "valid_depth_mask needs CV_32FC1 depth");
  cv::Mat mask(depth_m.size(), CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < depth_m.rows; ++r) {
    const float* d = depth_m.ptr<float>(r);
    unsigned char* m = mask.ptr<unsigned char>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      if (std::isfinite(d[c]) && d[c] > 0.0f) m[c] = kMaskOn;
    }
  }
  return mask;
}

}  // namespace splatmap
