#include "drivers/synthetic/material_patterns.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace splatmap::synthetic {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kCoarseWavelengthM = 0.8;  // blotch size of two_scale_noise
constexpr int kCoarseOctaves = 4;
constexpr double kFineWavelengthM = 0.16;  // coarsest grain of two_scale_noise
constexpr int kFineOctaves = 3;
constexpr double kPosterNoise = 0.2;   // brightness noise over a poster's print
constexpr double kPosterWarp = 3.0;    // stripe phase warp, radians per unit noise
constexpr double kPanelBlotch = 0.08;  // cabinet paint
constexpr double kPanelGrain = 0.35;
constexpr float kPanelGrooveShade = 0.55f;
constexpr double kShelfBackGrain = 0.3;   // dark back panel behind the books
constexpr double kSpineNoise = 0.15;      // brightness noise over the book spines
constexpr double kClothNoise = 0.3;       // brightness noise of the person's clothes
constexpr double kStripeDepth = 0.15;     // shirt stripes: relative brightness
constexpr double kPosterSlotM = 1.8;      // wall width per poster slot
constexpr double kPosterBorderM = 0.025;  // poster frame width
constexpr double kPosterBottomM = 1.0;    // lowest poster bottom edge above the floor
constexpr double kPosterTopGapM = 0.2;    // least wall above a poster
constexpr double kPosterMinWidthM = 0.45, kPosterMaxWidthM = 0.9;
constexpr double kPosterMinHeightM = 0.55, kPosterMaxHeightM = 1.0;
constexpr double kPosterSlotFill = 0.8;  // widest poster, fraction of its slot
constexpr double kStripesPerMMin = 3.0;  // poster stripes per metre along u
constexpr double kStripesPerMMax = 9.0;
constexpr double kStripeTiltPerM = 6.0;  // largest stripe frequency along v, 1/m
constexpr double kPosterWarpWavelengthM = 0.25;
constexpr double kDiscMinRadius = 0.2, kDiscMaxRadius = 0.45;  // fraction of the poster width
constexpr double kShelfPitchM = 0.4;  // vertical distance between shelf boards
constexpr double kBoardM = 0.03;      // shelf board thickness
constexpr double kBookMinWidthM = 0.02, kBookMaxWidthM = 0.06;
constexpr double kBookMinHeight = 0.55, kBookMaxHeight = 0.85;  // fraction of the shelf's gap
constexpr double kBookGapChance = 0.1;                // probability of a gap instead of a book
constexpr double kLabelV = 0.7, kLabelHeight = 0.05;  // dark label band on each spine
constexpr double kGrooveM = 0.008;                    // cabinet door groove width
constexpr double kPanelInsetM = 0.05;                 // groove distance from the door's edge
constexpr double kHandleM = 0.12;                     // door handle length
constexpr double kHandleV = 0.6;                      // handle bottom, fraction of the door height
constexpr double kWaistV = 0.46;   // clothing: trousers below this fraction of height
constexpr double kNeckV = 0.86;    // clothing: head above this fraction
constexpr double kStripeM = 0.06;  // clothing: shirt stripe period

int to_texels(const Texture& tex, double m) {
  return std::max(1, static_cast<int>(std::lround(m * tex.inv_texel_m)));
}

// Colourful pattern of a poster: warped stripes between two colours plus a few discs.
cv::Mat poster_image(cv::Size size, double texel_m, Rng& rng) {
  const cv::Vec3f c1 = random_saturated(rng), c2 = random_saturated(rng);
  const cv::Vec3f c3 = random_saturated(rng);
  const cv::Mat warp = fractal_noise(size, texel_m, kPosterWarpWavelengthM, 3, 1.0, rng);
  const cv::Mat grain = fractal_noise(size, texel_m, kFineWavelengthM, kFineOctaves, 1.0, rng);
  const double fu = rng.uniform(kStripesPerMMin, kStripesPerMMax);
  const double fv = rng.uniform(-kStripeTiltPerM, kStripeTiltPerM);
  cv::Mat img(size, CV_32FC3);
  for (int r = 0; r < size.height; ++r) {
    auto* out = img.ptr<cv::Vec3f>(r);
    for (int c = 0; c < size.width; ++c) {
      const double phase =
          kTwoPi * ((c * fu + r * fv) * texel_m) + kPosterWarp * warp.at<float>(r, c);
      const auto t = static_cast<float>(0.5 + 0.5 * std::sin(phase));
      out[c] = c1 * (1.0f - t) + c2 * t;
    }
  }
  const int discs = 2 + rng.below(3);
  for (int i = 0; i < discs; ++i) {
    const cv::Point centre(rng.below(size.width), rng.below(size.height));
    const double radius_rel = rng.uniform(kDiscMinRadius, kDiscMaxRadius);
    const int radius = std::max(2, static_cast<int>(radius_rel * size.width));
    cv::circle(img, centre, radius, cv::Scalar(c3[0], c3[1], c3[2]) * rng.uniform(0.7, 1.0),
               cv::FILLED, cv::LINE_AA);
  }
  return img.mul(modulate(grain, cv::Vec3f(1, 1, 1), kPosterNoise));
}

}  // namespace

cv::Vec3f jitter(const cv::Vec3f& colour, Rng& rng, double rel) {
  cv::Vec3f out;
  for (int c = 0; c < 3; ++c)
    out[c] = colour[c] * static_cast<float>(rng.uniform(1 - rel, 1 + rel));
  return out;
}

cv::Vec3f random_saturated(Rng& rng) {
  const double h = rng.uniform(0.0, 6.0), s = rng.uniform(0.55, 0.9), v = rng.uniform(150, 235);
  const double f = h - std::floor(h);
  const auto p = static_cast<float>(v * (1 - s)), q = static_cast<float>(v * (1 - s * f));
  const auto t = static_cast<float>(v * (1 - s * (1 - f))), w = static_cast<float>(v);
  switch (static_cast<int>(h)) {
    case 0:
      return {w, t, p};
    case 1:
      return {q, w, p};
    case 2:
      return {p, w, t};
    case 3:
      return {p, q, w};
    case 4:
      return {t, p, w};
    default:
      return {w, p, q};
  }
}

cv::Mat two_scale_noise(cv::Size size, double texel_m, const cv::Vec3f& colour, Rng& rng,
                        double coarse, double fine) {
  const cv::Mat n_coarse =
      fractal_noise(size, texel_m, kCoarseWavelengthM, kCoarseOctaves, 1.0, rng);
  const cv::Mat n_fine = fractal_noise(size, texel_m, kFineWavelengthM, kFineOctaves, 1.0, rng);
  return modulate(n_coarse * coarse + n_fine * fine, colour, 1.0);
}

void add_posters(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const double width_m = tex.image.cols * texel_m, height_m = tex.image.rows * texel_m;
  const int slots = std::max(1, static_cast<int>(width_m / kPosterSlotM));
  const double slot_m = width_m / slots;
  for (int i = 0; i < slots; ++i) {
    const double w =
        std::min(rng.uniform(kPosterMinWidthM, kPosterMaxWidthM), kPosterSlotFill * slot_m);
    const double h = std::min(rng.uniform(kPosterMinHeightM, kPosterMaxHeightM),
                              height_m - kPosterBottomM - kPosterTopGapM);
    if (h <= 4 * kPosterBorderM) continue;
    const double margin_m = 0.5 * (1.0 - kPosterSlotFill) * slot_m;
    const double u0 = i * slot_m + rng.uniform(margin_m, slot_m - margin_m - w);
    const double v0 = rng.uniform(kPosterBottomM, height_m - kPosterTopGapM - h);
    const cv::Vec3f frame = jitter(cv::Vec3f(40, 34, 30), rng, 0.2);
    paste(tex, u0, v0, u0 + w, v0 + h, cv::Mat(), frame);
    const double b = kPosterBorderM;
    const cv::Size size(to_texels(tex, w - 2 * b), to_texels(tex, h - 2 * b));
    paste(tex, u0 + b, v0 + b, u0 + w - b, v0 + h - b, poster_image(size, texel_m, rng));
  }
}

void painted_panel(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const std::array<cv::Vec3f, 4> paints = {cv::Vec3f(70, 100, 140), cv::Vec3f(150, 62, 55),
                                           cv::Vec3f(90, 130, 95), cv::Vec3f(222, 212, 188)};
  const cv::Vec3f paint = jitter(pick(paints, rng), rng, 0.05);
  tex.image = two_scale_noise(tex.image.size(), texel_m, paint, rng, kPanelBlotch, kPanelGrain);
  const int inset = to_texels(tex, kPanelInsetM), groove = to_texels(tex, kGrooveM);
  const int half = tex.image.cols / 2;
  const cv::Scalar dark = cv::Scalar(paint[0], paint[1], paint[2]) * kPanelGrooveShade;
  for (int door = 0; door < 2; ++door) {
    const cv::Rect panel(door * half + inset, inset, half - 2 * inset, tex.image.rows - 2 * inset);
    cv::rectangle(tex.image, panel, dark, groove);
    const int handle_u = door == 0 ? half - 2 * inset : half + inset;
    const cv::Rect handle(handle_u, static_cast<int>(kHandleV * tex.image.rows), inset,
                          to_texels(tex, kHandleM));
    cv::rectangle(tex.image, handle, cv::Scalar(30, 30, 32), cv::FILLED);
  }
}

void bookshelf(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const double width_m = tex.image.cols * texel_m, height_m = tex.image.rows * texel_m;
  tex.image =
      two_scale_noise(tex.image.size(), texel_m, cv::Vec3f(48, 40, 34), rng, 0.0, kShelfBackGrain);
  const cv::Vec3f board = jitter(cv::Vec3f(170, 128, 84), rng, 0.05);
  for (double v0 = 0.0; v0 < height_m; v0 += kShelfPitchM) {
    paste(tex, 0.0, v0, width_m, v0 + kBoardM, cv::Mat(), board);
    for (double u = kBoardM; u < width_m - kBoardM;) {
      const double w = rng.uniform(kBookMinWidthM, kBookMaxWidthM);
      if (rng.uniform() < kBookGapChance) {
        u += w;
        continue;
      }
      const double h = rng.uniform(kBookMinHeight, kBookMaxHeight) * (kShelfPitchM - kBoardM);
      const cv::Vec3f spine = random_saturated(rng) * static_cast<float>(rng.uniform(0.55, 1.0));
      const double u1 = std::min(u + w, width_m - kBoardM), bottom = v0 + kBoardM;
      paste(tex, u, bottom, u1, bottom + h, cv::Mat(), spine);
      paste(tex, u, bottom + kLabelV * h, u1, bottom + (kLabelV + kLabelHeight) * h, cv::Mat(),
            spine * 0.5f);
      u += w + texel_m;  // one dark texel between books
    }
  }
  const cv::Mat grain =
      fractal_noise(tex.image.size(), texel_m, kFineWavelengthM, kFineOctaves, 1.0, rng);
  tex.image = tex.image.mul(modulate(grain, cv::Vec3f(1, 1, 1), kSpineNoise));
}

void clothing(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const std::array<cv::Vec3f, 3> trousers = {cv::Vec3f(50, 60, 92), cv::Vec3f(72, 66, 60),
                                             cv::Vec3f(40, 40, 46)};
  const cv::Vec3f legs = jitter(pick(trousers, rng), rng, 0.1);
  const cv::Vec3f shirt = random_saturated(rng);
  const cv::Vec3f skin = jitter(cv::Vec3f(215, 175, 145), rng, 0.08);
  const cv::Mat fine =
      fractal_noise(tex.image.size(), texel_m, kFineWavelengthM, kFineOctaves, 1.0, rng);
  for (int r = 0; r < tex.image.rows; ++r) {
    const double v = (r + 0.5) / tex.image.rows;
    const double stripe = std::sin(kTwoPi * (r + 0.5) * texel_m / kStripeM);
    const auto stripes = static_cast<float>(1.0 - kStripeDepth * (1.0 - stripe) / 2.0);
    const cv::Vec3f colour = v < kWaistV ? legs : (v < kNeckV ? shirt * stripes : skin);
    auto* out = tex.image.ptr<cv::Vec3f>(r);
    for (int c = 0; c < tex.image.cols; ++c) {
      out[c] = colour * static_cast<float>(1.0 + kClothNoise * fine.at<float>(r, c));
    }
  }
}

}  // namespace splatmap::synthetic
