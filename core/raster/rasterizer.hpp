#pragma once
// CPU differentiable 3D Gaussian Splatting rasterizer: forward render and analytic backward
// (vector-Jacobian products) for every Gaussian parameter and for the camera pose.
//
// Forward (3DGS / DynaLite Eq. 1): EWA projection of each Gaussian with a low-pass dilation,
// near-plane and frustum culling, 16x16 tile binning with per-tile depth order, front-to-back
// alpha compositing with the standard clamps and early termination:
//   {C, D, O}(u) = sum_n {c_n, z_n(u), 1} * alpha_n * prod_{m<n} (1 - alpha_m),
//   C_final(u) = C(u) + T_final(u) * background.
// Exact definitions (the reference renderer in tests/support implements the same):
// - p_c = T_c_w * mean; culled if p_c.z < near_m. Sigma = R S S^T R^T with S =
// diag(exp(log_scale)),
//   R from the normalised quaternion. EWA: Sigma2d = J W Sigma W^T J^T + low_pass_px2 * I, W =
//   R_c_w, J = [fx/z, 0, -fx x/z^2; 0, fy/z, -fy y/z^2] evaluated with x/z and y/z clamped to
//   +-kFrustumClamp * 0.5 * width / fx (and height / fy) as in 3DGS (no gradient through a
//   clamped coordinate).
//   conic = Sigma2d^-1; mean2d = (fx x/z + cx, fy y/z + cy); pixel (px, py) is the point (px, py).
// - c_n = max(0, 0.5 + kShC0 * sh_dc_n) per channel (SH degree 0), z_n = p_c.z.
// - Per-pixel depth: z_n(u) = z_n + g_n . (u - mean2d), g_n the slope of the depth of maximum
//   response along the pixel rays at the mean, clamped (projection.hpp, depth_slope), so a flat
//   Gaussian renders the depth of its plane at every pixel, not its centre's.
// - alpha_n(u) = o_n exp(-0.5 d^T conic d), d = u - mean2d, o_n = sigmoid(opacity_logit_n).
//   The Gaussian touches pixel u only where alpha_n(u) >= alpha_min (its support is the ellipse
//   d^T conic d <= 2 ln(o_n / alpha_min); culled if o_n < alpha_min): tile culling is exact.
//   Then alpha_n is clamped to alpha_max.
// - Per pixel, Gaussians are composited in increasing z_n (centre depth) (ties: lower index first).
// Before adding
//   Gaussian n, if T * (1 - alpha_n) < transmittance_min, the pixel stops (n is not added).
//
// Backward: given dL/dC_final, dL/dD, dL/dO at the rendered pixels, returns dL/d(means,
// log_scales, quats (of the stored, unnormalised quaternion), opacity_logits, sh_dc) and dL/dxi
// for the pose, where the pose is perturbed on the left: T_c_w(xi) = SE3::exp(xi) * T_c_w,
// xi = (rho, phi) as in core/geometry/se3.hpp.
//
// Deterministic: outputs and gradients are bit-identical for any executor (per-thread work is
// reduced in an order that does not depend on the thread count). The loops run on the Executor
// the caller gives (core/common/executor.hpp); the Rasterizer starts no threads.
// No allocation in steady state: the Rasterizer keeps its buffers between calls.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/common/executor.hpp"
#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap::raster {

inline constexpr int kTileSize = 16;  ///< tile edge, pixels
/// Means outside this multiple of the half field of view are clamped in the EWA Jacobian (3DGS).
inline constexpr float kFrustumClamp = 1.3f;

/// The pixel loops' code path (rasterize.hpp). Both give bit-identical images and gradients; only
/// the per-Gaussian contribution statistic differs, in float rounding (lanes summed in another
/// grouping).
enum class TileKernel {
  kAuto,      ///< kAvx2 where the CPU has it, else kPortable
  kPortable,  ///< 4 pixels at a time, the baseline ISA of the target (SSE2, NEON)
  kAvx2,      ///< AVX2, forward 8 pixels at a time (x86-64 CPUs with AVX2 and FMA only)
};

/// Whether `kernel` can run here (kAuto and kPortable always can).
bool tile_kernel_available(TileKernel kernel);
/// The path kAuto picks here; any other value as given.
TileKernel resolve_tile_kernel(TileKernel kernel);

/// How the Gaussians on a pixel combine.
enum class Blend {
  /// Front-to-back alpha compositing in centre-depth order (3DGS); differentiable.
  kComposite,
  /// The front surface of each pixel, order-independent within it. In centre-depth order, the
  /// first Gaussian at the pixel starts its surface at its per-pixel depth z_s; one with
  /// alpha >= kSurfaceSolidAlpha starts it again if it lies in front by more than the band, or
  /// behind by more while the surface holds no such (solid) Gaussian yet (edge spill in front
  /// of a surface). The members, the Gaussians from the last start on whose per-pixel depth is
  /// within the band of z_s, give O = 1 - prod(1 - alpha_i) and C = O sum(alpha_i c_i) / W,
  /// D = O sum(alpha_i z_i) / W, W = sum(alpha_i) (+ background x (1 - O) for colour); the
  /// others (weak splats in front, everything behind) are left out. A pixel stops once it is
  /// solid and a Gaussian's nearest per-pixel depth lies behind its band.
  /// Compositing overlapping splats of one surface in centre-depth order gives the nearer
  /// neighbour most of each pixel: on a slanted surface the render shows the texture shifted by
  /// up to half a seed spacing toward the near side, a view-dependent distortion that biases
  /// tracking (measured: 0.3 px mean on the synthetic room's freshly seeded map). Differentiable
  /// too, but the optimiser does not fit a map well under it (a seeded keyframe's own view:
  /// 27.2 dB, 31.8 dB after 10 iterations, 23.5 dB after 100; composited 27.4 / 35.9 / 46.0):
  /// maps are fit and published composited, and the tracker renders its model with kSurface
  /// while the map is mostly seeds (TrackerConfig::surface_model_max_steps).
  kSurface,
};

/// Alpha at a pixel from which a Gaussian can start the surface of Blend::kSurface.
inline constexpr float kSurfaceSolidAlpha = 0.3f;
/// Surface band of Blend::kSurface: max(kSurfaceBandMinM, kSurfaceBandRel x depth), metres.
inline constexpr float kSurfaceBandMinM = 0.02f;
inline constexpr float kSurfaceBandRel = 0.015f;

struct RasterConfig {
  float near_m = 0.01f;             ///< Gaussians with camera z below this are culled, metres
  float low_pass_px2 = 0.3f;        ///< EWA low-pass: added to the 2D covariance diagonal, px^2
  float alpha_min = 1.0f / 255.0f;  ///< contributions with smaller alpha are skipped
  float alpha_max = 0.99f;          ///< alpha is clamped to at most this
  float transmittance_min = 1e-4f;  ///< stop compositing a pixel below this transmittance
  TileKernel kernel = TileKernel::kAuto;  ///< pixel loops: auto (avx2 where the CPU has it),
                                          ///< portable or avx2
  Blend blend = Blend::kComposite;  ///< Gaussians on a pixel: composite (3DGS alpha compositing
                                    ///< in depth order) or surface (each pixel's front surface,
                                    ///< order-independent)

  /// Checks the fields; the error names the field and its bound.
  Status validate() const;
};

/// What to render: camera (no distortion) at any pyramid level, pose, background.
struct RenderView {
  PinholeCamera camera;
  SE3 T_c_w;                                             ///< world-to-camera
  Eigen::Vector3f background = Eigen::Vector3f::Zero();  ///< colour where T_final > 0
};

/// Optional subsets. Empty spans mean "all".
struct RenderSubset {
  /// Gaussians to use (indices into the map, any order, no duplicates), e.g. the "reliable
  /// Gaussians" of GS-SLAM's fine tracking stage. Gradients of the others are zero.
  std::span<const int32_t> gaussian_ids;
  /// Pixels to render (y * width + x, any order, no duplicates), e.g. a strided grid for budgeted
  /// iterations. Other pixels of the outputs are left at zero.
  std::span<const int32_t> pixel_ids;
};

/// Pixel indices of a strided grid (every `stride`-th pixel in x and y, from `offset`).
std::vector<int32_t> strided_pixels(int width, int height, int stride, int offset = 0);

/// Forward outputs, images row-major [H, W(, 3)].
struct RenderOutput {
  int width = 0;
  int height = 0;
  std::vector<float> color;                ///< [H, W, 3] RGB including background
  std::vector<float> depth;                ///< [H, W] alpha-blended depth D (not normalised), m
  std::vector<float> alpha;                ///< [H, W] accumulated opacity O = 1 - T_final
  std::vector<float> final_transmittance;  ///< [H, W] T_final
  std::vector<int32_t> last_contributor;   ///< [H, W] count of list entries processed (backward)
  // Blend::kSurface only (else empty), for backward(): [H, W].
  std::vector<int32_t> surface_first;  ///< list entry that last started the pixel's surface
  std::vector<float> surface_depth;    ///< its per-pixel depth z_s, m
  std::vector<float> surface_weight;   ///< W = sum of the members' alpha
  // Per-Gaussian statistics of this render, [N] (N = map size; unused Gaussians get 0).
  std::vector<uint8_t> visible;     ///< 1 if it contributed to at least one pixel
  std::vector<float> contribution;  ///< sum over pixels of alpha * T
  std::vector<float> radius_px;     ///< screen radius of the support ellipse, 0 if culled
};

/// dL/d(outputs) at the rendered pixels; a null pointer means a zero gradient for that output.
struct RenderGradInput {
  const float* v_color = nullptr;  // [H, W, 3] dL/dC_final
  const float* v_depth = nullptr;  // [H, W] dL/dD
  const float* v_alpha = nullptr;  // [H, W] dL/dO
};

struct RenderGradients {
  std::vector<float> v_means;           ///< [N, 3]
  std::vector<float> v_log_scales;      ///< [N, 3]
  std::vector<float> v_quats;           ///< [N, 4] w.r.t. the stored (unnormalised) quaternion
  std::vector<float> v_opacity_logits;  ///< [N]
  std::vector<float> v_sh_dc;           ///< [N, 3]
  Vector6d v_pose = Vector6d::Zero();   ///< dL/dxi, T_c_w(xi) = exp(xi) * T_c_w
};

class Rasterizer {
 public:
  /// config must validate (checked). The loops run on `executor`, which must outlive this.
  explicit Rasterizer(const RasterConfig& config, Executor& executor = serial());
  ~Rasterizer();
  Rasterizer(const Rasterizer&) = delete;
  Rasterizer& operator=(const Rasterizer&) = delete;

  /// Renders `map` (SH degree 0 colours are used; higher bands are ignored). The returned
  /// reference stays valid until the next forward(). The map must not change before backward().
  const RenderOutput& forward(const GaussianMap& map, const RenderView& view,
                              const RenderSubset& subset = {});

  /// Gradients of the last forward() (same map, view and subset). `grads` arrays are resized to
  /// the map size and overwritten; set want_pose / want_gaussians false to skip either part.
  void backward(const RenderGradInput& grad_in, RenderGradients& grads, bool want_gaussians = true,
                bool want_pose = true);

  /// Blend of the next forward() (config.blend until set); backward() follows its forward().
  void set_blend(Blend blend) { config_.blend = blend; }
  Blend blend() const { return config_.blend; }

  /// Bytes held by this rasterizer's buffers (capacity of every workspace array): most grow
  /// with the map (per Gaussian and per tile entry), the rest with the image.
  size_t workspace_bytes() const;

 private:
  struct Workspace;
  RasterConfig config_;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace splatmap::raster
