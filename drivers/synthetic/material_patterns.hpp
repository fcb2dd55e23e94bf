#pragma once
// Building blocks of the procedural materials (internal to drivers/synthetic).

#include <array>
#include <cstddef>
#include <opencv2/core.hpp>

#include "drivers/synthetic/random.hpp"
#include "drivers/synthetic/texture.hpp"

namespace splatmap::synthetic {

/// Multiplies each channel by a uniform factor in [1 - rel, 1 + rel].
cv::Vec3f jitter(const cv::Vec3f& colour, Rng& rng, double rel);

template <size_t N>
cv::Vec3f pick(const std::array<cv::Vec3f, N>& palette, Rng& rng) {
  return palette[static_cast<size_t>(rng.below(static_cast<int>(N)))];
}

/// A vivid colour: random hue, high saturation, medium-high value (R, G, B in [0, 255]).
cv::Vec3f random_saturated(Rng& rng);

/// colour * (1 + coarse * n_coarse + fine * n_fine): blotches of tens of centimetres plus
/// centimetre-scale grain.  Returns [size] CV_32FC3.
cv::Mat two_scale_noise(cv::Size size, double texel_m, const cv::Vec3f& colour, Rng& rng,
                        double coarse, double fine);

/// Framed posters with colourful patterns, one per slot along the wall, at eye height.
void add_posters(Texture& tex, Rng& rng);

void painted_panel(Texture& tex, Rng& rng);
void bookshelf(Texture& tex, Rng& rng);
void clothing(Texture& tex, Rng& rng);

}  // namespace splatmap::synthetic
