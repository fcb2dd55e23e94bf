// Rasterizer orchestration, backward: per-tile pixel backward into per-entry slots, then per
// Gaussian (slots summed in tile order) the projection and covariance VJPs and the pose term.
#include <algorithm>
#include <cmath>

#include "core/common/check.hpp"
#include "core/raster/covariance.hpp"
#include "core/raster/rasterizer.hpp"
#include "core/raster/workspace.hpp"

namespace splatmap::raster {
namespace {

/// Gaussians per block of the pose reduction; blocks are summed in order (thread-independent).
constexpr int64_t kPoseBlock = 512;

/// Sum of the Gaussian's tile slots, in tile order.
void sum_slots(const RasterWorkspace& w, size_t g, double* v) {  // v: [kGradSlotSize]
  std::fill(v, v + kGradSlotSize, 0.0);
  for (int32_t e = w.bins.entry_offset[g]; e < w.bins.entry_offset[g + 1]; ++e) {
    const float* slot = &w.grad_slots[static_cast<size_t>(e) * kGradSlotSize];
    for (int k = 0; k < kGradSlotSize; ++k) v[k] += slot[k];
  }
}

void zero_gaussian(size_t g, RenderGradients& grads) {
  std::fill_n(&grads.v_means[3 * g], 3, 0.0f);
  std::fill_n(&grads.v_log_scales[3 * g], 3, 0.0f);
  std::fill_n(&grads.v_quats[4 * g], 4, 0.0f);
  grads.v_opacity_logits[g] = 0.0f;
  std::fill_n(&grads.v_sh_dc[3 * g], 3, 0.0f);
}

/// Chain rule from the 2D slot sums of Gaussian g to its parameters; returns its dL/dxi.
Vector6d gaussian_vjp(const RasterWorkspace& w, size_t g, bool want_gaussians,
                      RenderGradients& grads) {
  const GaussianMap& map = *w.map;
  const ViewParams& view = w.view;
  double v[kGradSlotSize];
  sum_slots(w, g, v);
  const float* m = &map.means()[3 * g];
  const Eigen::Vector3d p_c = view.R_c_w * Eigen::Vector3d(m[0], m[1], m[2]) + view.t_c_w;
  const Covariance cov = covariance<double>(&map.quats()[4 * g], &map.log_scales()[3 * g]);
  const Projection pr = project(view, p_c, cov.M);
  // Slot b is dL/db with b used twice in q: the symmetric matrix gradient has b / 2 off-diagonal.
  Eigen::Matrix2d v_conic;
  v_conic << v[kSlotConicA], 0.5 * v[kSlotConicB], 0.5 * v[kSlotConicB], v[kSlotConicC];
  ProjectionGrad pg = project_vjp(
      view, p_c, cov.M, pr, Eigen::Vector2d(v[kSlotMeanX], v[kSlotMeanY]), v_conic, v[kSlotDepth]);
  const Eigen::Matrix3d A_slope = depth_slope_vjp(
      view, p_c, cov.M, Eigen::Vector2d(v[kSlotSlopeX], v[kSlotSlopeY]), pg.v_p_c, pg.v_M);
  if (want_gaussians) {
    const Eigen::Vector3d v_mean = view.R_c_w.transpose() * pg.v_p_c;
    for (int k = 0; k < 3; ++k) grads.v_means[3 * g + k] = static_cast<float>(v_mean[k]);
    covariance_vjp(cov, pg.v_M, &grads.v_quats[4 * g], &grads.v_log_scales[3 * g]);
    const double o = w.proj[g].opacity;
    grads.v_opacity_logits[g] = static_cast<float>(v[kSlotOpacity] * o * (1.0 - o));
    for (int k = 0; k < 3; ++k) {
      // The colour clamp max(0, .) stops the gradient where it clamps.
      const bool clamped = !(sh_dc_to_rgb(map.sh_dc()[3 * g + k]) > 0.0f);
      grads.v_sh_dc[3 * g + k] = clamped ? 0.0f : static_cast<float>(kShC0 * v[kSlotColorR + k]);
    }
  }
  return pose_vjp(pr.ewa.J, p_c, pg.v_p_c, pg.v_J, A_slope);
}

void resize_gradients(size_t n, RenderGradients& grads) {
  grads.v_means.resize(3 * n);
  grads.v_log_scales.resize(3 * n);
  grads.v_quats.resize(4 * n);
  grads.v_opacity_logits.resize(n);
  grads.v_sh_dc.resize(3 * n);
}

}  // namespace

void Rasterizer::backward(const RenderGradInput& grad_in, RenderGradients& grads,
                          bool want_gaussians, bool want_pose) {
  Workspace& w = *ws_;
  SPLATMAP_CHECK(w.map != nullptr, "Rasterizer::backward before forward");
  const size_t n = w.map->size();
  Executor& ex = *w.executor;
  resize_gradients(n, grads);
  grads.v_pose.setZero();
  if (!want_gaussians) {
    for_each_blocked(ex, static_cast<int64_t>(n), kGaussianBlock,
                     [&](int64_t g) { zero_gaussian(static_cast<size_t>(g), grads); });
    if (!want_pose) return;
  }

  w.grad_slots.resize(w.bins.entry_tile.size() * kGradSlotSize);
  std::vector<TileScratch>& scratch = w.scratch_for(ex);
  for_each_dynamic(ex, w.num_tiles, [&](int64_t tile, int worker) {
    rasterize_tile_backward(w.ctx, static_cast<int>(tile), grad_in, w.out,
                            scratch[static_cast<size_t>(worker)], w.grad_slots.data());
  });

  // Blocks of Gaussians in index order (fixed, so the pose sum order is too). Unlisted ones
  // (culled or outside the subset) get zero gradients.
  const auto total = static_cast<int64_t>(n);
  const int64_t blocks = (total + kPoseBlock - 1) / kPoseBlock;
  w.pose_blocks.assign(static_cast<size_t>(blocks) * 6, 0.0);
  for_each_dynamic(ex, blocks, [&](int64_t b, int) {
    Vector6d sum = Vector6d::Zero();
    for (int64_t i = b * kPoseBlock; i < std::min(total, (b + 1) * kPoseBlock); ++i) {
      const auto g = static_cast<size_t>(i);
      if (w.bins.entry_offset[g] != w.bins.entry_offset[g + 1]) {
        sum += gaussian_vjp(w, g, want_gaussians, grads);
      } else if (want_gaussians) {
        zero_gaussian(g, grads);
      }
    }
    std::copy(sum.data(), sum.data() + 6, &w.pose_blocks[static_cast<size_t>(b) * 6]);
  });
  if (!want_pose) return;
  for (int64_t b = 0; b < blocks; ++b) {
    for (int k = 0; k < 6; ++k) grads.v_pose[k] += w.pose_blocks[static_cast<size_t>(b * 6 + k)];
  }
}

}  // namespace splatmap::raster
