#pragma once
// The Gaussian map: a structure of float32 arrays, one entry per Gaussian, in the layout of the
// 3D Gaussian Splatting PLY (scales are natural logs, opacity is a logit, rotations are unit
// quaternions w-first, colour is spherical harmonics with f_rest channel-major).

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/common/check.hpp"
#include "core/common/status.hpp"

namespace splatmap {

/// Zeroth-order real spherical harmonic Y_0^0 = 1 / (2 sqrt(pi)).
inline constexpr float kShC0 = 0.28209479177387814f;
/// Highest supported spherical-harmonics degree (as in 3DGS).
inline constexpr int kMaxShDegree = 3;

/// SH coefficients per colour channel beyond DC for degree d: (d + 1)^2 - 1.
constexpr int sh_rest_per_channel(int sh_degree) { return (sh_degree + 1) * (sh_degree + 1) - 1; }
/// SH coefficients beyond DC for all three channels: 3 ((d + 1)^2 - 1).
constexpr int sh_rest_count(int sh_degree) { return 3 * sh_rest_per_channel(sh_degree); }

/// DC coefficient whose colour is `rgb` (0..1): f_dc = (rgb - 0.5) / C0.
inline float rgb_to_sh_dc(float rgb) { return (rgb - 0.5f) / kShC0; }
/// Colour (0..1, unclamped) of a DC coefficient: rgb = 0.5 + C0 * f_dc.
inline float sh_dc_to_rgb(float f_dc) { return 0.5f + kShC0 * f_dc; }

/// Logistic function: opacity from its logit.
inline float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }
/// Inverse of sigmoid; p is clamped to [kLogitEps, 1 - kLogitEps] so the result stays finite.
float logit(float p);

/// One Gaussian as plain values (for building maps and reading one entry).
struct GaussianParams {
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();       ///< centre in the world frame, metres
  Eigen::Vector3f log_scale = Eigen::Vector3f::Zero();  ///< natural log of the std-dev, log metres
  Eigen::Vector4f quat{1.0f, 0.0f, 0.0f, 0.0f};         ///< unit rotation (w, x, y, z)
  float opacity_logit = 0.0f;                           ///< logit of the opacity
  Eigen::Vector3f sh_dc = Eigen::Vector3f::Zero();      ///< DC SH coefficient per channel (R, G, B)
  std::vector<float> sh_rest;  ///< [3 * sh_rest_per_channel(d)] all R, then all G, then all B
};

/// Per-Gaussian bookkeeping for densification, pruning and compaction (one entry per Gaussian).
struct GaussianStats {
  std::vector<uint32_t> times_seen;  ///< [N] number of frames in which the Gaussian was visible
  std::vector<uint32_t> optimised_steps;  ///< [N] mapping optimiser steps it took part in
  std::vector<float> contribution_sum;    ///< [N] accumulated alpha-blending weight over frames
  std::vector<float> max_radius_px;       ///< [N] largest projected radius seen, pixels
  std::vector<int64_t> created_frame;     ///< [N] index of the frame that created the Gaussian
  /// [N] 1 if seeded at a guessed depth (a hole without observed depth): colour only, so
  /// tracking leaves it out of its renders.
  std::vector<uint8_t> depth_guessed;

  void resize(size_t n);
};

/// Applies an old -> new index remap (as returned by GaussianMap::compact) to a per-Gaussian
/// array with `stride` values per Gaussian, e.g. an Adam moment buffer [N, stride].
/// The kept new indices must be 0, 1, 2, ... in old-index order (-1 = removed).
template <class T>
void apply_remap(const std::vector<int32_t>& remap, size_t stride, std::vector<T>& values) {
  SPLATMAP_CHECK(values.size() == remap.size() * stride, "apply_remap: array size != N * stride");
  size_t kept = 0;
  for (size_t old_i = 0; old_i < remap.size(); ++old_i) {
    if (remap[old_i] < 0) continue;
    SPLATMAP_CHECK(static_cast<size_t>(remap[old_i]) == kept, "apply_remap: remap not compacting");
    for (size_t k = 0; k < stride; ++k) values[kept * stride + k] = values[old_i * stride + k];
    ++kept;
  }
  values.resize(kept * stride);
}

class GaussianMap {
 public:
  /// An empty map whose Gaussians carry SH up to `sh_degree` (0..kMaxShDegree).
  explicit GaussianMap(int sh_degree = 0);

  int sh_degree() const { return sh_degree_; }
  /// Floats per Gaussian in sh_rest: 3 ((d + 1)^2 - 1).
  size_t sh_rest_stride() const { return static_cast<size_t>(sh_rest_count(sh_degree_)); }
  size_t size() const { return opacity_logits_.size(); }
  bool empty() const { return size() == 0; }

  void reserve(size_t n);
  void clear();
  /// Grows or shrinks to n Gaussians; new ones are at the origin with unit scale, identity
  /// rotation, opacity 0.5, grey colour and zero statistics.
  void resize(size_t n);
  /// Appends one Gaussian with zero statistics; p.sh_rest must hold sh_rest_stride() values.
  void push_back(const GaussianParams& p);
  GaussianParams get(size_t i) const;
  /// Appends every Gaussian of `other` (same SH degree, checked), statistics included.
  void append(const GaussianMap& other);
  /// Bytes one Gaussian takes in this map's arrays (parameters and statistics).
  size_t bytes_per_gaussian() const;

  /// Keeps the Gaussians with keep[i] != 0 (order preserved) in every array, statistics
  /// included. Returns the old -> new index remap (-1 for removed) for apply_remap().
  std::vector<int32_t> compact(const std::vector<uint8_t>& keep);  // keep: [N]

  /// Checks array sizes agree, every value is finite and every quaternion is non-zero.
  Status validate() const;

  std::span<const float> means() const { return means_; }                    // [N, 3]
  std::span<const float> log_scales() const { return log_scales_; }          // [N, 3]
  std::span<const float> quats() const { return quats_; }                    // [N, 4] (w, x, y, z)
  std::span<const float> opacity_logits() const { return opacity_logits_; }  // [N]
  std::span<const float> sh_dc() const { return sh_dc_; }                    // [N, 3]
  std::span<const float> sh_rest() const { return sh_rest_; }  // [N, sh_rest_stride()]
  std::span<float> means() { return means_; }
  std::span<float> log_scales() { return log_scales_; }
  std::span<float> quats() { return quats_; }
  std::span<float> opacity_logits() { return opacity_logits_; }
  std::span<float> sh_dc() { return sh_dc_; }
  std::span<float> sh_rest() { return sh_rest_; }

  /// Statistics arrays; change values freely, never their sizes (validate() reports it).
  const GaussianStats& stats() const { return stats_; }
  GaussianStats& stats() { return stats_; }

 private:
  int sh_degree_ = 0;
  std::vector<float> means_;           // [N, 3]
  std::vector<float> log_scales_;      // [N, 3]
  std::vector<float> quats_;           // [N, 4]
  std::vector<float> opacity_logits_;  // [N]
  std::vector<float> sh_dc_;           // [N, 3]
  std::vector<float> sh_rest_;         // [N, sh_rest_stride()]
  GaussianStats stats_;
};

}  // namespace splatmap
