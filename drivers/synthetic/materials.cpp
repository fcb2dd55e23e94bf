#include "drivers/synthetic/materials.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "drivers/synthetic/material_patterns.hpp"

namespace splatmap::synthetic {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kColourJitter = 0.05;  // per-channel spread of a palette colour

// Walls: blotchy paint with strong centimetre grain, a skirting board, posters.
constexpr double kPlasterBlotch = 0.15;    // relative brightness of the coarse noise
constexpr double kPlasterGrain = 0.4;      // relative brightness of the fine noise
constexpr double kSkirtingHeightM = 0.10;  // skirting board along the wall's foot
constexpr double kSkirtingGrain = 0.1;

// Floor: staggered planks with grain along them.
constexpr double kPlankWidthM = 0.18;
constexpr double kPlankMinLengthM = 0.8;
constexpr double kPlankMaxLengthM = 1.6;
constexpr double kPlankGrain = 0.4;        // relative brightness of the grain
constexpr double kGrainWavelengthM = 0.1;  // grain wavelength across the plank
constexpr double kGrainStretch = 6.0;      // grain is this much longer along the plank
constexpr float kPlankTintMin = 0.78f;     // per-plank brightness range
constexpr float kPlankTintSpan = 0.4f;
constexpr float kGapShade = 0.45f;  // brightness of gaps between planks and tiles
constexpr double kGapM = 0.012;     // gap width

// Ceiling: acoustic tiles.
constexpr double kTileM = 0.6;
constexpr double kTileBlotch = 0.06;
constexpr double kTileGrain = 0.35;
constexpr float kTileTintMin = 0.88f;
constexpr float kTileTintSpan = 0.16f;

// Furniture wood: grain plus warped rings.
constexpr double kWoodGrain = 0.25;
constexpr double kWoodRing = 0.12;
constexpr double kRingWarp = 2.0;  // ring phase warp, periods per unit noise
constexpr double kRingWarpWavelengthM = 0.4;
constexpr double kRingWarpStretch = 3.0;
constexpr double kRingMinPeriodM = 0.02;
constexpr double kRingMaxPeriodM = 0.035;

// Upholstery: two-colour check with fine weave noise.
constexpr double kCheckMinPeriodM = 0.07;
constexpr double kCheckMaxPeriodM = 0.12;
constexpr double kWeaveWavelengthM = 0.04;
constexpr double kWeave = 0.25;

const std::array<cv::Vec3f, 5> kWallColours = {cv::Vec3f(225, 212, 190), cv::Vec3f(195, 212, 225),
                                               cv::Vec3f(228, 200, 178), cv::Vec3f(200, 222, 196),
                                               cv::Vec3f(214, 206, 226)};
const std::array<cv::Vec3f, 3> kWoodColours = {cv::Vec3f(156, 104, 62), cv::Vec3f(190, 150, 100),
                                               cv::Vec3f(120, 78, 50)};

void plaster(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const cv::Vec3f colour = jitter(pick(kWallColours, rng), rng, kColourJitter);
  tex.image =
      two_scale_noise(tex.image.size(), texel_m, colour, rng, kPlasterBlotch, kPlasterGrain);
  const double width_m = tex.image.cols * texel_m;
  const cv::Vec3f skirting = jitter(cv::Vec3f(235, 232, 225), rng, kColourJitter);
  const cv::Size skirting_size(tex.image.cols,
                               std::max(1, static_cast<int>(kSkirtingHeightM / texel_m)));
  paste(tex, 0.0, 0.0, width_m, kSkirtingHeightM,
        two_scale_noise(skirting_size, texel_m, skirting, rng, 0.0, kSkirtingGrain));
  add_posters(tex, rng);
}

void wood_floor(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const cv::Vec3f base = jitter(pick(kWoodColours, rng), rng, kColourJitter);
  const cv::Mat grain =
      fractal_noise(tex.image.size(), texel_m, kGrainWavelengthM, 3, kGrainStretch, rng);
  const uint64_t key = rng.next_u64();
  for (int r = 0; r < tex.image.rows; ++r) {
    const double v_m = (r + 0.5) * texel_m;
    const auto plank = static_cast<uint64_t>(v_m / kPlankWidthM);
    const double row_rand = unit_float(hash64(key, plank));
    const double length_m = kPlankMinLengthM + (kPlankMaxLengthM - kPlankMinLengthM) * row_rand;
    const double offset_m = row_rand * length_m;  // staggers the joints from row to row
    const bool v_gap = v_m - static_cast<double>(plank) * kPlankWidthM < kGapM;
    auto* out = tex.image.ptr<cv::Vec3f>(r);
    for (int c = 0; c < tex.image.cols; ++c) {
      const double s = ((c + 0.5) * texel_m + offset_m) / length_m;
      const auto piece = static_cast<uint64_t>(s);
      const bool u_gap = (s - std::floor(s)) * length_m < kGapM;
      const float tint = kPlankTintMin + kPlankTintSpan * unit_float(hash64(key ^ piece, plank));
      const float lum = tint * static_cast<float>(1.0 + kPlankGrain * grain.at<float>(r, c));
      out[c] = base * (v_gap || u_gap ? kGapShade * lum : lum);
    }
  }
}

void ceiling_tiles(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const cv::Vec3f base = jitter(cv::Vec3f(226, 224, 218), rng, kColourJitter);
  tex.image = two_scale_noise(tex.image.size(), texel_m, base, rng, kTileBlotch, kTileGrain);
  const uint64_t key = rng.next_u64();
  for (int r = 0; r < tex.image.rows; ++r) {
    const double v_m = (r + 0.5) * texel_m;
    const auto tile_v = static_cast<uint64_t>(v_m / kTileM);
    auto* out = tex.image.ptr<cv::Vec3f>(r);
    for (int c = 0; c < tex.image.cols; ++c) {
      const double u_m = (c + 0.5) * texel_m;
      const auto tile_u = static_cast<uint64_t>(u_m / kTileM);
      const bool groove = std::fmod(u_m, kTileM) < kGapM || std::fmod(v_m, kTileM) < kGapM;
      const float tint = kTileTintMin + kTileTintSpan * unit_float(hash64(key ^ tile_v, tile_u));
      out[c] *= groove ? kGapShade : tint;
    }
  }
}

void wood(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const cv::Vec3f base = jitter(pick(kWoodColours, rng), rng, kColourJitter);
  const cv::Mat grain =
      fractal_noise(tex.image.size(), texel_m, kGrainWavelengthM, 3, kGrainStretch, rng);
  const cv::Mat warp =
      fractal_noise(tex.image.size(), texel_m, kRingWarpWavelengthM, 2, kRingWarpStretch, rng);
  const double ring_period_m = rng.uniform(kRingMinPeriodM, kRingMaxPeriodM);
  for (int r = 0; r < tex.image.rows; ++r) {
    const double v_m = (r + 0.5) * texel_m;
    auto* out = tex.image.ptr<cv::Vec3f>(r);
    for (int c = 0; c < tex.image.cols; ++c) {
      const double ring =
          std::sin(kTwoPi * (v_m / ring_period_m + kRingWarp * warp.at<float>(r, c)));
      const double lum = 1.0 + kWoodGrain * grain.at<float>(r, c) + kWoodRing * ring;
      out[c] = base * static_cast<float>(lum);
    }
  }
}

void fabric(Texture& tex, Rng& rng) {
  const double texel_m = 1.0 / tex.inv_texel_m;
  const cv::Vec3f a = random_saturated(rng) * 0.8f;
  const cv::Vec3f b = a * 0.6f + cv::Vec3f(60, 60, 60);  // the check's second, duller colour
  const double period_m = rng.uniform(kCheckMinPeriodM, kCheckMaxPeriodM);
  const cv::Mat weave = fractal_noise(tex.image.size(), texel_m, kWeaveWavelengthM, 2, 1.0, rng);
  for (int r = 0; r < tex.image.rows; ++r) {
    const double sv = std::sin(kTwoPi * (r + 0.5) * texel_m / period_m);
    auto* out = tex.image.ptr<cv::Vec3f>(r);
    for (int c = 0; c < tex.image.cols; ++c) {
      const double su = std::sin(kTwoPi * (c + 0.5) * texel_m / period_m);
      const auto t = static_cast<float>(0.5 + 0.25 * (su + sv));
      const auto lum = static_cast<float>(1.0 + kWeave * weave.at<float>(r, c));
      out[c] = (a * (1.0f - t) + b * t) * lum;
    }
  }
}

}  // namespace

Texture make_material(Material material, double width_m, double height_m, double texel_m,
                      double shade, Rng& rng) {
  Texture tex = make_blank_texture(width_m, height_m, texel_m);
  switch (material) {
    case Material::kPlaster:
      plaster(tex, rng);
      break;
    case Material::kWoodFloor:
      wood_floor(tex, rng);
      break;
    case Material::kCeilingTiles:
      ceiling_tiles(tex, rng);
      break;
    case Material::kWood:
      wood(tex, rng);
      break;
    case Material::kPaintedPanel:
      painted_panel(tex, rng);
      break;
    case Material::kFabric:
      fabric(tex, rng);
      break;
    case Material::kBookshelf:
      bookshelf(tex, rng);
      break;
    case Material::kClothing:
      clothing(tex, rng);
      break;
  }
  finish_texture(tex, shade);
  return tex;
}

}  // namespace splatmap::synthetic
