#include "drivers/synthetic/texture.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/common/check.hpp"

namespace splatmap::synthetic {
namespace {

constexpr double kMinWavelengthTexels = 4.0;  // finest noise wavelength kept, texels
constexpr double kPersistence = 0.5;          // amplitude ratio of successive octaves
constexpr double kEdgeBlurSigmaTexels = 0.7;  // softens hard pattern edges (anti-aliasing)
constexpr int kMinTexels = 2;                 // smallest texture side, texels

int texels(double extent_m, double texel_m) {
  return std::max(kMinTexels, static_cast<int>(std::ceil(extent_m / texel_m)));
}

}  // namespace

Texture make_blank_texture(double width_m, double height_m, double texel_m) {
  SPLATMAP_CHECK(texel_m > 0.0 && width_m > 0.0 && height_m > 0.0, "bad texture extent");
  Texture tex;
  tex.inv_texel_m = static_cast<float>(1.0 / texel_m);
  tex.image = cv::Mat::zeros(texels(height_m, texel_m), texels(width_m, texel_m), CV_32FC3);
  return tex;
}

cv::Mat fractal_noise(cv::Size size, double texel_m, double wavelength_m, int octaves,
                      double stretch_u, Rng& rng) {
  cv::Mat sum = cv::Mat::zeros(size, CV_32FC1);
  double amplitude = 1.0;
  double total = 0.0;
  for (int o = 0; o < octaves; ++o) {
    const double wl_v = wavelength_m / std::pow(2.0, o) / texel_m;  // texels
    const double wl_u = wl_v * stretch_u;
    if (wl_v < kMinWavelengthTexels) break;
    const int cols = static_cast<int>(std::ceil(size.width / wl_u)) + 2;
    const int rows = static_cast<int>(std::ceil(size.height / wl_v)) + 2;
    cv::Mat lattice(rows, cols, CV_32FC1);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        lattice.at<float>(r, c) = static_cast<float>(rng.uniform(-1.0, 1.0));
      }
    }
    cv::Mat up;
    const cv::Size up_size(static_cast<int>(std::ceil(cols * wl_u)),
                           static_cast<int>(std::ceil(rows * wl_v)));
    cv::resize(lattice, up, up_size, 0.0, 0.0, cv::INTER_CUBIC);
    cv::scaleAdd(up(cv::Rect(cv::Point(0, 0), size)), amplitude, sum, sum);
    total += amplitude;
    amplitude *= kPersistence;
  }
  if (total > 0.0) sum *= 1.0 / total;
  return sum;
}

cv::Mat modulate(const cv::Mat& noise, const cv::Vec3f& colour, double amplitude) {
  cv::Mat out(noise.size(), CV_32FC3);
  for (int r = 0; r < noise.rows; ++r) {
    const float* n = noise.ptr<float>(r);
    auto* o = out.ptr<cv::Vec3f>(r);
    for (int c = 0; c < noise.cols; ++c) {
      o[c] = colour * static_cast<float>(1.0 + amplitude * n[c]);
    }
  }
  return out;
}

void paste(Texture& tex, double u0_m, double v0_m, double u1_m, double v1_m, const cv::Mat& patch,
           const cv::Vec3f& colour) {
  const double s = tex.inv_texel_m;
  const cv::Rect want(
      cv::Point(static_cast<int>(std::lround(u0_m * s)), static_cast<int>(std::lround(v0_m * s))),
      cv::Point(static_cast<int>(std::lround(u1_m * s)), static_cast<int>(std::lround(v1_m * s))));
  const cv::Rect rect = want & cv::Rect(0, 0, tex.image.cols, tex.image.rows);
  if (rect.empty()) return;
  if (patch.empty()) {
    tex.image(rect).setTo(colour);
    return;
  }
  cv::Mat resized;
  cv::resize(patch, resized, want.size(), 0.0, 0.0, cv::INTER_LINEAR);
  resized(cv::Rect(rect.tl() - want.tl(), rect.size())).copyTo(tex.image(rect));
}

void finish_texture(Texture& tex, double shade) {
  tex.image *= shade;
  cv::GaussianBlur(tex.image, tex.image, cv::Size(0, 0), kEdgeBlurSigmaTexels, 0.0,
                   cv::BORDER_REPLICATE);
  cv::Mat rgba;
  cv::cvtColor(tex.image, rgba, cv::COLOR_RGB2RGBA);
  rgba.convertTo(tex.texels, CV_8U);  // rounds and saturates to [0, 255]
  tex.image.release();
}

}  // namespace splatmap::synthetic
