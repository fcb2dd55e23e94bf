#pragma once
// Comparisons of the fast rasterizer with the double reference: forward images, and gradients
// against central finite differences of the reference forward of a weighted scalar loss.

#include <cstdint>
#include <string>
#include <vector>

#include "core/raster/rasterizer.hpp"
#include "tests/support/raster_scenes.hpp"
#include "tests/support/reference_renderer.hpp"

namespace splatmap::test {

/// Loss weights L = sum(w_c * C_final) + sum(w_d * D) + sum(w_a * O) over the rendered pixels.
struct LossWeights {
  std::vector<float> color;  // [H, W, 3]
  std::vector<float> depth;  // [H, W]
  std::vector<float> alpha;  // [H, W]

  raster::RenderGradInput grad_input() const { return {color.data(), depth.data(), alpha.data()}; }
};

/// Uniform weights in [-1, 1] (depth weights scaled down by `depth_scale`).
LossWeights random_weights(int width, int height, uint32_t seed, float depth_scale = 0.3f);

raster::RenderView make_view(const RasterScene& scene, const Eigen::Vector3f& background);
RefView to_ref_view(const raster::RenderView& view);
RefSubset to_ref_subset(const raster::RenderSubset& subset);

/// Max absolute differences over the rendered, unambiguous pixels.
struct ForwardDiff {
  double color = 0.0, depth = 0.0, alpha = 0.0, transmittance = 0.0;
  int compared = 0;         ///< pixels compared
  int ambiguous = 0;        ///< rendered pixels skipped as ambiguous (see RefOutput::ambiguous)
  int nonzero_outside = 0;  ///< pixels outside the subset whose fast outputs are not all zero
};
ForwardDiff compare_forward(const raster::RenderOutput& fast, const RefOutput& ref);

/// Expects the fast forward to match the reference to `tol` on colour, depth and opacity.
void expect_forward_matches(const raster::RenderOutput& fast, const RefOutput& ref, double tol,
                            const std::string& what);

struct GradCheckOptions {
  double eps = 1e-6;           ///< central-difference step (in each parameter's own unit)
  double rtol = 1e-3;          ///< relative tolerance on each gradient entry
  double atol_rel = 2e-4;      ///< absolute tolerance as a fraction of the group's largest |FD|
  double atol = 1e-6;          ///< absolute floor
  std::vector<int> gaussians;  ///< Gaussians to check (empty = all)
  bool check_pose = true;
  double max_skipped_fraction = 0.2;  ///< FDs straddling a discrete decision are skipped
  int threads = 1;                    ///< the fast renderer's pool (service/runtime/thread_pool)
};

struct GradCheckReport {
  int checked = 0;
  int skipped = 0;
  int failed = 0;
};

/// Runs the fast forward + backward with `weights` and checks every requested gradient entry
/// against central differences of the reference loss (EXPECTs name the entry). Returns the fast
/// gradients in `fast_grads` for further checks.
GradCheckReport check_gradients(const GaussianMap& map, const raster::RenderView& view,
                                const raster::RasterConfig& config,
                                const raster::RenderSubset& subset, const LossWeights& weights,
                                const GradCheckOptions& options,
                                raster::RenderGradients* fast_grads = nullptr);

/// A config for finite differences: tiny alpha_min (negligible cutoff jump), one thread.
raster::RasterConfig fd_config();

/// `count` distinct indices of [0, n) in a random order (Gaussian or pixel subsets).
std::vector<int32_t> random_ids(int count, int n, uint32_t seed);

}  // namespace splatmap::test
