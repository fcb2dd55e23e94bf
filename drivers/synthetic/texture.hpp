#pragma once
// Colour images laid on the scene's planar faces, addressed in metres from the face's corner, and
// the noise fields the procedural materials are built from.

#include <algorithm>
#include <cstdint>
#include <opencv2/core.hpp>

#include "drivers/synthetic/random.hpp"

namespace splatmap::synthetic {

struct Texture {
  cv::Mat image;   ///< [H, W] CV_32FC3, R, G, B in [0, 255], while a material is built; row ~ v
  cv::Mat texels;  ///< [H, W] CV_8UC4, R, G, B, unused: the finished texture that sample() reads
  float inv_texel_m = 100.0f;  ///< texels per metre

  /// Bilinear colour at face coordinates (u_m, v_m), clamped to the edge texels.
  void sample(float u_m, float v_m, float* rgb) const {  // rgb: [3]
    const float x = std::clamp(u_m * inv_texel_m - 0.5f, 0.0f, static_cast<float>(texels.cols - 1));
    const float y = std::clamp(v_m * inv_texel_m - 0.5f, 0.0f, static_cast<float>(texels.rows - 1));
    const int x0 = static_cast<int>(x);
    const int y0 = static_cast<int>(y);
    const int dx = x0 + 1 < texels.cols ? 4 : 0;
    const int dy = y0 + 1 < texels.rows ? 1 : 0;
    const float ax = x - static_cast<float>(x0);
    const float ay = y - static_cast<float>(y0);
    const uint8_t* p0 = texels.ptr<uint8_t>(y0) + 4 * x0;
    const uint8_t* p1 = texels.ptr<uint8_t>(y0 + dy) + 4 * x0;
    for (int c = 0; c < 3; ++c) {
      const float top = p0[c] + ax * static_cast<float>(p0[c + dx] - p0[c]);
      const float bottom = p1[c] + ax * static_cast<float>(p1[c + dx] - p1[c]);
      rgb[c] = top + ay * (bottom - top);
    }
  }
};

/// Texture of a face of `width_m` x `height_m` at `texel_m` per texel, black, at least 2x2 texels.
Texture make_blank_texture(double width_m, double height_m, double texel_m);

/// Multi-octave value noise in about [-1, 1] on a [rows, cols] texel grid: random lattices with
/// spacing wavelength_m, wavelength_m / 2, ..., bicubically upsampled and summed with halving
/// amplitudes. Octaves finer than a few texels are dropped, so the field never aliases.
/// stretch_u > 1 elongates features along u (wood grain, brushed paint).
cv::Mat fractal_noise(cv::Size size, double texel_m, double wavelength_m, int octaves,
                      double stretch_u, Rng& rng);  // returns [rows, cols] CV_32FC1

/// Colour image colour * (1 + amplitude * noise), noise [H, W] CV_32FC1.
cv::Mat modulate(const cv::Mat& noise, const cv::Vec3f& colour, double amplitude);  // [H, W] 32FC3

/// Fills the rectangle [u0_m, u1_m) x [v0_m, v1_m) of `tex` with `patch` resized to fit, or with a
/// solid colour when patch is empty. Coordinates are clipped to the texture.
void paste(Texture& tex, double u0_m, double v0_m, double u1_m, double v1_m, const cv::Mat& patch,
           const cv::Vec3f& colour = {});

/// Last step of every material: multiply by the face's shading, soften one-texel edges and store
/// as 8-bit `texels` (releasing the float image).
void finish_texture(Texture& tex, double shade);

}  // namespace splatmap::synthetic
