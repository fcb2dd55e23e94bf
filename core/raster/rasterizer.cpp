// Rasterizer orchestration, forward: project -> bin -> sort -> tile lists -> composite -> stats.
#include "core/raster/rasterizer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "core/common/buffers.hpp"
#include "core/raster/covariance.hpp"
#include "core/raster/rasterize.hpp"
#include "core/raster/workspace.hpp"

namespace splatmap::raster {
namespace {

/// Relative growth of q_max for binning only, so float rounding in the pixel test can never
/// reach a pixel outside the listed tiles (the pixel loop applies the exact bound).
constexpr double kBinningSlack = 1e-5;

Error bad(const std::string& field, const std::string& bound, double value) {
  return Error{ErrorCode::kInvalidArgument,
               "raster." + field + " must be " + bound + ", got " + std::to_string(value)};
}

/// False only when the support of a Gaussian at camera point p_c (z >= near) cannot reach the
/// image, checked before its covariance is built (most of a room's map is outside the view).
/// support_pixel_rect's half-width is sqrt(q xx) with xx = |T_0 M|^2 + low_pass, T_0 = J_0 W
/// (W a rotation, so |T_0|^2 = J_00^2 + J_02^2 = (fx / z)^2 (1 + ux^2) with |ux| <= lim_x) and
/// M = R diag(s) (singular values s), so xx <= (fx / z)^2 (1 + lim_x^2) s_max^2 + low_pass; the
/// same for y. A margin (1 % and 1 px) covers float rounding, so a Gaussian culled here is one
/// whose rect would be empty: renders are unchanged.
bool may_reach_image(const ViewParamsT<float>& view, const Eigen::Vector3f& p_c,
                     const float* log_scale, double q, int width, int height) {
  constexpr double kRelMargin = 1.01, kPxMargin = 1.0;
  const double s_max =
      std::exp(static_cast<double>(std::max({log_scale[0], log_scale[1], log_scale[2]})));
  const double inv_z = 1.0 / static_cast<double>(p_c.z());
  const double lim_x = view.lim_x, lim_y = view.lim_y;
  const double fx_z = view.fx * inv_z, fy_z = view.fy * inv_z;
  const double xx = fx_z * fx_z * (1.0 + lim_x * lim_x) * s_max * s_max + view.low_pass_px2;
  const double yy = fy_z * fy_z * (1.0 + lim_y * lim_y) * s_max * s_max + view.low_pass_px2;
  const double ex = kRelMargin * std::sqrt(q * xx) + kPxMargin;
  const double ey = kRelMargin * std::sqrt(q * yy) + kPxMargin;
  const double u = view.fx * p_c.x() * inv_z + view.cx;
  const double v = view.fy * p_c.y() * inv_z + view.cy;
  return u + ex >= 0.0 && u - ex <= width - 1.0 && v + ey >= 0.0 && v - ey <= height - 1.0;
}

/// Projects Gaussian g; returns its number of listed tiles (0 = culled). Writes proj, ellipse
/// and the first kCachedTiles hit tiles.
int project_one(const GaussianMap& map, const RasterConfig& cfg, const ViewParamsT<float>& view,
                const TileContext& ctx, size_t g, ProjectedGaussian& proj, SupportEllipse& ellipse,
                CachedTiles& cached, float& radius_px) {
  const float* m = &map.means()[3 * g];
  const Eigen::Vector3f p_c = view.R_c_w * Eigen::Vector3f(m[0], m[1], m[2]) + view.t_c_w;
  if (!(p_c.z() >= cfg.near_m)) return 0;
  const double o = 1.0 / (1.0 + std::exp(-static_cast<double>(map.opacity_logits()[g])));
  if (o < cfg.alpha_min) return 0;
  const double q_max = 2.0 * std::log(o / cfg.alpha_min);
  if (!may_reach_image(view, p_c, &map.log_scales()[3 * g], q_max * (1.0 + kBinningSlack),
                       ctx.width, ctx.height)) {
    return 0;
  }
  const Eigen::Matrix3f M = covariance<float>(&map.quats()[4 * g], &map.log_scales()[3 * g]).M;
  const ProjectionT<float> pr = project(view, p_c, M);
  const Eigen::Matrix2d cov2d = pr.cov2d.cast<double>();
  if (!(cov2d.determinant() > 0.0)) return 0;
  ellipse = {pr.mean2d.x(),  pr.mean2d.y(),  pr.conic(0, 0),
             pr.conic(0, 1), pr.conic(1, 1), q_max * (1.0 + kBinningSlack)};
  const PixelRect rect =
      support_pixel_rect(ellipse, cov2d(0, 0), cov2d(1, 1), ctx.width, ctx.height);
  if (rect.empty()) return 0;
  int k = 0;
  const int count = for_each_hit_tile(ellipse, rect, kTileSize, ctx.tiles_x, [&](int tile) {
    if (k < kCachedTiles) cached.tile[k++] = tile;
  });
  if (count == 0) return 0;
  proj.mx = pr.mean2d.x();
  proj.my = pr.mean2d.y();
  proj.a = pr.conic(0, 0);
  proj.b = pr.conic(0, 1);
  proj.c = pr.conic(1, 1);
  proj.opacity = static_cast<float>(o);
  proj.q_max = static_cast<float>(q_max);
  const float* sh = &map.sh_dc()[3 * g];
  proj.r = std::max(0.0f, sh_dc_to_rgb(sh[0]));
  proj.g = std::max(0.0f, sh_dc_to_rgb(sh[1]));
  proj.bl = std::max(0.0f, sh_dc_to_rgb(sh[2]));
  proj.depth = p_c.z();
  const DepthSlopeT<float> slope = depth_slope(view, p_c, M);
  proj.gx = slope.g.x();
  proj.gy = slope.g.y();
  proj.x0 = rect.x0;
  proj.y0 = rect.y0;
  proj.x1 = rect.x1;
  proj.y1 = rect.y1;
  const double half_trace = 0.5 * cov2d.trace();
  const double lambda_max =
      half_trace + std::sqrt(std::max(0.0, half_trace * half_trace - cov2d.determinant()));
  radius_px = static_cast<float>(std::sqrt(q_max * lambda_max));
  return count;
}

template <typename S>
ViewParamsT<S> make_view(const RenderView& v, const RasterConfig& cfg) {
  ViewParamsT<S> p;
  p.fx = static_cast<S>(v.camera.fx);
  p.fy = static_cast<S>(v.camera.fy);
  p.cx = static_cast<S>(v.camera.cx);
  p.cy = static_cast<S>(v.camera.cy);
  p.lim_x = static_cast<S>(kFrustumClamp * 0.5 * v.camera.width / v.camera.fx);
  p.lim_y = static_cast<S>(kFrustumClamp * 0.5 * v.camera.height / v.camera.fy);
  p.low_pass_px2 = cfg.low_pass_px2;
  p.R_c_w = v.T_c_w.rotation_matrix().cast<S>();
  p.t_c_w = v.T_c_w.translation().cast<S>();
  return p;
}

void resize_output(RenderOutput& out, int width, int height, size_t n, bool surface) {
  const size_t pixels = static_cast<size_t>(width) * static_cast<size_t>(height);
  const size_t surface_pixels = surface ? pixels : 0;
  out.surface_first.resize(surface_pixels);
  out.surface_depth.resize(surface_pixels);
  out.surface_weight.resize(surface_pixels);
  out.width = width;
  out.height = height;
  out.color.resize(3 * pixels);
  out.depth.resize(pixels);
  out.alpha.resize(pixels);
  out.final_transmittance.resize(pixels);
  out.last_contributor.resize(pixels);
  assign_fill(out.visible, n, uint8_t{0});
  assign_fill(out.contribution, n, 0.0f);
  assign_fill(out.radius_px, n, 0.0f);
}

/// Tile entries of listed Gaussian g (its cached tiles, or the ellipse test again).
void fill_entries(RasterWorkspace& w, size_t g) {
  const ProjectedGaussian& p = w.proj[g];
  int32_t* out = &w.bins.entry_tile[static_cast<size_t>(w.bins.entry_offset[g])];
  const int count = w.bins.entry_offset[g + 1] - w.bins.entry_offset[g];
  if (count <= kCachedTiles) {
    std::copy_n(w.cached_tiles[g].tile, count, out);
    return;
  }
  for_each_hit_tile(w.ellipse[g], PixelRect{p.x0, p.y0, p.x1, p.y1}, kTileSize, w.ctx.tiles_x,
                    [&](int tile) { *out++ = tile; });
}

/// visible_ids = listed_ids sorted by depth (ties: lower index first).
void sort_listed(RasterWorkspace& w) {
  assign_range(w.visible_ids, w.listed_ids.begin(), w.listed_ids.end());
  w.sort_buffers.keys.resize(w.visible_ids.size());
  for (size_t k = 0; k < w.visible_ids.size(); ++k) {
    w.sort_buffers.keys[k] = depth_key(w.proj[static_cast<size_t>(w.visible_ids[k])].depth);
  }
  sort_by_depth(w.visible_ids, w.sort_buffers);
}

/// Projects the active Gaussians, lists each in the tiles its support ellipse hits and builds
/// the per-tile depth-ordered lists.
void project_and_bin(const GaussianMap& map, const RasterConfig& cfg, RasterWorkspace& w) {
  const size_t n = map.size();
  Executor& ex = *w.executor;
  TileContext& ctx = w.ctx;
  w.proj.resize(n);
  w.ellipse.resize(n);
  w.cached_tiles.resize(n);
  assign_fill(w.bins.entry_offset, n + 1, int32_t{0});
  for_each_blocked(ex, static_cast<int64_t>(w.active.size()), kGaussianBlock, [&](int64_t i) {
    const auto g = static_cast<size_t>(w.active[static_cast<size_t>(i)]);
    w.bins.entry_offset[g + 1] = project_one(map, cfg, w.view_f, ctx, g, w.proj[g], w.ellipse[g],
                                             w.cached_tiles[g], w.out.radius_px[g]);
  });
  w.listed_ids.resize(w.active.size());
  size_t listed_count = 0;  // branch-free compaction: listing is unpredictable per Gaussian
  for (const int32_t g : w.active) {
    w.listed_ids[listed_count] = g;
    listed_count += w.bins.entry_offset[static_cast<size_t>(g) + 1] > 0 ? 1 : 0;
  }
  w.listed_ids.resize(listed_count);
  std::partial_sum(w.bins.entry_offset.begin(), w.bins.entry_offset.end(),
                   w.bins.entry_offset.begin());
  w.bins.entry_tile.resize(static_cast<size_t>(w.bins.entry_offset[n]));
  // The (serial) depth sort and the tile entries are independent: one thread sorts while the
  // others fill entries.
  constexpr int64_t kSortTask = 0;
  const auto listed = static_cast<int64_t>(w.listed_ids.size());
  for_each_dynamic(ex, 1 + (listed + kGaussianBlock - 1) / kGaussianBlock, [&](int64_t task, int) {
    if (task == kSortTask) return sort_listed(w);
    for (int64_t i = (task - 1) * kGaussianBlock; i < std::min(listed, task * kGaussianBlock);
         ++i) {
      fill_entries(w, static_cast<size_t>(w.listed_ids[static_cast<size_t>(i)]));
    }
  });
  w.bins.build_tile_lists(w.visible_ids, w.num_tiles, ex);
  ctx.proj = w.proj.data();
  ctx.tile_start = w.bins.tile_start.data();
  ctx.tile_gauss = w.bins.tile_gauss.data();
  ctx.tile_entry = w.bins.tile_entry.data();
  ctx.radius_px = w.out.radius_px.data();
}

}  // namespace

bool tile_kernel_available(TileKernel kernel) {
  if (kernel != TileKernel::kAvx2) return true;
#if SPLATMAP_TILE_AVX2
  static const bool has_avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has_avx2;
#else
  return false;
#endif
}

TileKernel resolve_tile_kernel(TileKernel kernel) {
  if (kernel != TileKernel::kAuto) return kernel;
  return tile_kernel_available(TileKernel::kAvx2) ? TileKernel::kAvx2 : TileKernel::kPortable;
}

Status RasterConfig::validate() const {
  if (!(near_m > 0.0f)) return bad("near_m", "> 0", near_m);
  if (!(low_pass_px2 > 0.0f)) return bad("low_pass_px2", "> 0", low_pass_px2);
  if (!(alpha_min > 0.0f && alpha_min < 1.0f)) return bad("alpha_min", "in (0, 1)", alpha_min);
  if (!(alpha_max >= alpha_min && alpha_max < 1.0f)) {
    return bad("alpha_max", "in [alpha_min, 1)", alpha_max);
  }
  if (!(transmittance_min > 0.0f && transmittance_min < 1.0f)) {
    return bad("transmittance_min", "in (0, 1)", transmittance_min);
  }
  if (!tile_kernel_available(kernel)) {
    return Error{ErrorCode::kInvalidArgument,
                 "raster.kernel avx2 needs an x86-64 CPU with AVX2 and FMA, which this is not "
                 "(use auto or portable)"};
  }
  return std::nullopt;
}

std::vector<int32_t> strided_pixels(int width, int height, int stride, int offset) {
  SPLATMAP_CHECK(stride >= 1 && offset >= 0, "strided_pixels: stride >= 1, offset >= 0");
  std::vector<int32_t> ids;
  for (int y = offset; y < height; y += stride) {
    for (int x = offset; x < width; x += stride) ids.push_back(y * width + x);
  }
  return ids;
}

Rasterizer::Rasterizer(const RasterConfig& config, Executor& executor)
    : config_(config), ws_(std::make_unique<Workspace>()) {
  SPLATMAP_CHECK(!config.validate().has_value(), "RasterConfig does not validate");
  ws_->scratch.resize(static_cast<size_t>(executor.concurrency()));
  ws_->executor = &executor;
}

Rasterizer::~Rasterizer() = default;

size_t Rasterizer::workspace_bytes() const {
  const Workspace& w = *ws_;
  const auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  const RenderOutput& o = w.out;
  return b(w.active) + b(w.proj) + b(w.ellipse) + b(w.cached_tiles) + b(w.bins.entry_offset) +
         b(w.bins.entry_tile) + b(w.bins.tile_start) + b(w.bins.tile_gauss) + b(w.bins.tile_entry) +
         b(w.bins.chunk_cursor) + b(w.visible_ids) + b(w.listed_ids) + b(w.sort_buffers.keys) +
         b(w.sort_buffers.keys_tmp) + b(w.sort_buffers.ids_tmp) + b(w.sort_buffers.hist) +
         b(w.pixel_selected) + b(w.contribution_slots) + b(w.grad_slots) + b(w.pose_blocks) +
         b(o.color) + b(o.depth) + b(o.alpha) + b(o.final_transmittance) + b(o.last_contributor) +
         b(o.visible) + b(o.contribution) + b(o.radius_px) + b(o.surface_first) +
         b(o.surface_depth) + b(o.surface_weight);
}

const RenderOutput& Rasterizer::forward(const GaussianMap& map, const RenderView& view,
                                        const RenderSubset& subset) {
  Workspace& w = *ws_;
  const size_t n = map.size();
  const int width = view.camera.width, height = view.camera.height;
  SPLATMAP_CHECK(width > 0 && height > 0 && width <= INT16_MAX && height <= INT16_MAX,
                 "Rasterizer::forward: image empty or over 32767 px");
  w.map = &map;
  w.view = make_view<double>(view, config_);
  w.view_f = make_view<float>(view, config_);
  TileContext& ctx = w.ctx;
  ctx = TileContext{};
  ctx.width = width;
  ctx.height = height;
  ctx.tiles_x = (width + kTileSize - 1) / kTileSize;
  w.num_tiles = ctx.tiles_x * ((height + kTileSize - 1) / kTileSize);
  ctx.alpha_max = config_.alpha_max;
  ctx.transmittance_min = config_.transmittance_min;
  ctx.avx2 = resolve_tile_kernel(config_.kernel) == TileKernel::kAvx2;
  ctx.surface = config_.blend == Blend::kSurface;
  for (int k = 0; k < 3; ++k) ctx.background[k] = view.background[k];
  resize_output(w.out, width, height, n, ctx.surface);

  // Gaussians in use, in increasing index order (depth ties then keep the lower index first).
  if (subset.gaussian_ids.empty()) {
    w.active.resize(n);
    std::iota(w.active.begin(), w.active.end(), 0);
  } else {
    assign_range(w.active, subset.gaussian_ids.begin(), subset.gaussian_ids.end());
    std::sort(w.active.begin(), w.active.end());
    SPLATMAP_CHECK(w.active.front() >= 0 && static_cast<size_t>(w.active.back()) < n,
                   "Rasterizer::forward: Gaussian id out of range");
  }
  project_and_bin(map, config_, w);

  if (!subset.pixel_ids.empty()) {
    w.pixel_selected.assign(static_cast<size_t>(width) * static_cast<size_t>(height), 0);
    for (const int32_t p : subset.pixel_ids) {
      SPLATMAP_CHECK(p >= 0 && static_cast<size_t>(p) < w.pixel_selected.size(),
                     "Rasterizer::forward: pixel id out of range");
      w.pixel_selected[static_cast<size_t>(p)] = 1;
    }
    ctx.pixel_selected = w.pixel_selected.data();
  }
  w.contribution_slots.resize(w.bins.entry_tile.size());
  std::vector<TileScratch>& scratch = w.scratch_for(*w.executor);
  for_each_dynamic(*w.executor, w.num_tiles, [&](int64_t tile, int worker) {
    rasterize_tile_forward(ctx, static_cast<int>(tile), scratch[static_cast<size_t>(worker)], w.out,
                           w.contribution_slots.data());
  });
  // Per-Gaussian statistics, summed over the Gaussian's entries in tile order.
  for_each_blocked(*w.executor, static_cast<int64_t>(w.listed_ids.size()), kGaussianBlock,
                   [&](int64_t i) {
                     const auto g = static_cast<size_t>(w.listed_ids[static_cast<size_t>(i)]);
                     float sum = 0.0f;
                     for (int32_t e = w.bins.entry_offset[g]; e < w.bins.entry_offset[g + 1]; ++e) {
                       sum += w.contribution_slots[static_cast<size_t>(e)];
                     }
                     w.out.contribution[g] = sum;
                     w.out.visible[g] = sum > 0.0f ? 1 : 0;
                   });
  return w.out;
}

}  // namespace splatmap::raster
