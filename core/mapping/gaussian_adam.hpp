#pragma once
// Adam over the Gaussian map's parameter arrays (the mapping optimiser): one first/second moment
// pair per parameter array, one learning rate per parameter group.
// - Bias correction uses a per-Gaussian step count, so a Gaussian appended by expansion takes an
//   unbiased first step of about lr whatever the age of the rest of the map.
// - Sparse ("visible Adam", as gsplat's SparseAdam): Gaussians not marked active in a step (not
//   visible in the render) keep their parameters, moments and step count unchanged.
// - Quaternions are renormalised to unit length after each step (the map stores unit rotations).
// Growth: resize() appends zero moments and zero step counts. Removal: apply_remap() with the
// remap that GaussianMap::compact() returned keeps the state aligned with the map.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/map/gaussian_map.hpp"
#include "core/map/map_edit.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

/// Adam learning rates per parameter group, in units of the stored parameter per step.
struct AdamRates {
  float means_m = 0.0f;         ///< means, metres
  float log_scales = 0.0f;      ///< log-scales
  float quats = 0.0f;           ///< quaternion components
  float opacity_logits = 0.0f;  ///< opacity logits
  float sh_dc = 0.0f;           ///< SH DC coefficients
  /// Means and SH DC of a Gaussian step lr x min(1, t / warmup_steps) at its t-th step (0 = off).
  uint32_t warmup_steps = 0;
};

class GaussianAdam {
 public:
  /// State bytes per Gaussian: two moments of 3 + 3 + 4 + 1 + 3 floats and a step count.
  static constexpr size_t kBytesPerGaussian = 2 * 14 * sizeof(float) + sizeof(uint32_t);

  /// Number of Gaussians the state covers.
  size_t size() const { return steps_.size(); }
  /// Grows (zero moments, zero step counts) or truncates the state to n Gaussians.
  void resize(size_t n);
  /// Applies an old -> new remap from GaussianMap::compact() (size() must equal remap.size()).
  void apply_remap(const std::vector<int32_t>& remap);
  /// Follows a MapEdit (size() must equal edit.keep.size()): kept Gaussians keep their state
  /// bit for bit, in their new places; each added Gaussian gets the weighted mean of its
  /// members' moments and the largest of their step counts (no reset, so no first-step jump).
  void apply_edit(const MapEdit& edit);
  /// Step count of Gaussian i (for tests and diagnostics).
  uint32_t steps(size_t i) const { return steps_[i]; }

  /// One Adam step on `map` with gradients `grads` (arrays sized map.size()) for the Gaussians
  /// with active[i] != 0. size() must equal map.size(). Loops run on `ex`.
  void step(const raster::RenderGradients& grads, std::span<const uint8_t> active,  // active: [N]
            const AdamRates& rates, Executor& ex, GaussianMap& map);

 private:
  /// Bias-correction factors 1 / (1 - beta^t) for t = 0 .. table size - 1 (index 0 unused).
  void ensure_bias_table(uint32_t max_step);

  static constexpr int kGroups = 5;            // means, log_scales, quats, opacity_logits, sh_dc
  std::array<std::vector<float>, kGroups> m_;  // first moments, [N, stride of the group]
  std::array<std::vector<float>, kGroups> v_;  // second moments, [N, stride of the group]
  std::vector<uint32_t> steps_;                // [N] steps taken per Gaussian
  std::vector<float> inv_bc1_, inv_bc2_;       // bias-correction tables, indexed by step
};

}  // namespace splatmap
