#include <algorithm>

#include "core/raster/fast_exp.hpp"
#include "core/raster/rasterize.hpp"

namespace splatmap::raster {
namespace {

// Per-lane partial sums of the q-gradient moments, kept in the slots of the 2D quantities they
// become after the reduction (v_q = dL/dq): sum v_q dx, sum v_q dy, sum v_q dx^2,
// sum v_q dx dy, sum v_q dy^2.
constexpr int kSumQdx = kSlotMeanX, kSumQdy = kSlotMeanY, kSumQdxdx = kSlotConicA,
              kSumQdxdy = kSlotConicB, kSumQdydy = kSlotConicC;

/// Per-lane partial sums of one Gaussian in one tile (a local of the tile loop, so the compiler
/// can keep it in registers across segments).
template <int L>
using LaneSums = float[kGradSlotSize][L];

/// Adds one lane's share of a Gaussian's gradients: colour and depth weight w (the pixel's
/// dL/dC, dL/dD times dC/dc, dD/dz), and dL/do = v_op (with dq through q = -2 ln(alpha / o)).
template <int L>
inline void add_lane_gradients(LaneSums<L>& sum, int l, float w, float vr, float vg, float vb,
                               float vd, float v_op, float op, float dx, float dy, float dy2) {
  sum[kSlotColorR][l] += w * vr;
  sum[kSlotColorG][l] += w * vg;
  sum[kSlotColorB][l] += w * vb;
  const float wvd = w * vd;
  sum[kSlotDepth][l] += wvd;
  sum[kSlotSlopeX][l] += wvd * dx;
  sum[kSlotSlopeY][l] += wvd * dy;
  sum[kSlotOpacity][l] += v_op;
  const float v_q = -0.5f * op * v_op;
  sum[kSumQdx][l] += v_q * dx;
  sum[kSumQdy][l] += v_q * dy;
  sum[kSumQdxdx][l] += v_q * dx * dx;
  sum[kSumQdxdy][l] += v_q * dx * dy;
  sum[kSumQdydy][l] += v_q * dy2;
}

/// Walks Gaussian j of the tile back over one segment of L pixels, adding its gradients to sum.
template <int L>
void backward_segment(const TileGaussians& gs, int j, int base, float px0, float dy,
                      float alpha_max, TileScratch& s, LaneSums<L>& sum) {
  const float mx = gs.mx[j], a = gs.a[j], op = gs.op[j], q_max = gs.q_max[j];
  const float b2dy = 2.0f * gs.b[j] * dy, dy2 = dy * dy, cdy2 = gs.c[j] * dy2;
  const float cr = gs.r[j], cg = gs.g[j], cb = gs.bl[j];
  const float z_row = gs.z[j] + gs.gy[j] * dy, gx = gs.gx[j];  // per-pixel depth, this row
  float* T = s.T + base;
  float* P = s.aux[1] + base;
  const float* vr = s.acc[0] + base;
  const float* vg = s.acc[1] + base;
  const float* vb = s.acc[2] + base;
  const float* vd = s.acc[3] + base;
  const float* vo = s.aux[0] + base;
  const int32_t* last = s.last + base;
  for (int l = 0; l < L; ++l) {
    const float dx = (px0 + static_cast<float>(l)) - mx;
    const float q = quad_form(a, b2dy, cdy2, dx);
    const float gauss = exp_nonpositive(-0.5f * q);
    const float raw = op * gauss;
    const float alpha = std::min(alpha_max, raw);
    const bool in = (q <= q_max) & (j < last[l]);
    const float inv = 1.0f / (1.0f - alpha);
    const float z = z_row + gx * dx;
    const float k = vr[l] * cr + vg[l] * cg + vb[l] * cb + vd[l] * z + vo[l];
    // dL/dalpha = T_before k - P / (1 - alpha), T_before = T_after / (1 - alpha).
    const float v_alpha = (T[l] * k - P[l]) * inv;
    const float t_before = T[l] * inv;
    const float w = in ? alpha * t_before : 0.0f;
    T[l] = in ? t_before : T[l];
    P[l] += w * k;
    // The alpha_max clamp stops the gradient to o and q.
    const float v_op = (in & (raw <= alpha_max)) ? v_alpha * gauss : 0.0f;
    add_lane_gradients<L>(sum, l, w, vr[l], vg[l], vb[l], vd[l], v_op, op, dx, dy, dy2);
  }
}

/// Loads the tile's final state and output gradients (segments of L pixels); returns the
/// largest last contributor.
template <int L>
int init_tile_pixels(const TileContext& ctx, int x_org, int y_org, const RenderGradInput& in,
                     const RenderOutput& out, TileScratch& s) {
  int max_last = 0;
  for (int seg = 0; seg < kTilePixels / L; ++seg) {
    int32_t seg_max = 0;
    for (int l = 0; l < L; ++l) {
      const int p = seg * L + l;
      const int x = x_org + p % kTileSize, y = y_org + p / kTileSize;
      const bool inside = x < ctx.width && y < ctx.height;
      const int i = inside ? y * ctx.width + x : 0;
      s.last[p] = inside ? out.last_contributor[i] : 0;
      s.T[p] = inside ? out.final_transmittance[i] : 0.0f;
      for (int k = 0; k < 3; ++k) {
        s.acc[k][p] = inside && in.v_color != nullptr ? in.v_color[3 * i + k] : 0.0f;
      }
      s.acc[3][p] = inside && in.v_depth != nullptr ? in.v_depth[i] : 0.0f;
      s.aux[0][p] = inside && in.v_alpha != nullptr ? in.v_alpha[i] : 0.0f;
      s.aux[1][p] = s.T[p] * (s.acc[0][p] * ctx.background[0] + s.acc[1][p] * ctx.background[1] +
                              s.acc[2][p] * ctx.background[2]);
      seg_max = std::max(seg_max, s.last[p]);
    }
    s.seg_count[seg] = seg_max;
    max_last = std::max<int>(max_last, seg_max);
  }
  return max_last;
}

/// Sums the lanes (fixed order) into the entry's slot, turning q-moments into 2D gradients.
template <int L>
void reduce_lanes(const TileGaussians& gs, int j, const LaneSums<L>& sum, float* slot) {
  float total[kGradSlotSize];
  for (int k = 0; k < kGradSlotSize; ++k) {
    float t = 0.0f;
    for (int l = 0; l < L; ++l) t += sum[k][l];
    total[k] = t;
  }
  const float a = gs.a[j], b = gs.b[j], c = gs.c[j];
  // dq/dmean2d = -(2 (a dx + b dy), 2 (b dx + c dy)); dq/d(a, b, c) = (dx^2, 2 dx dy, dy^2).
  // The per-pixel depth z + g . (u - mean2d) adds -g dL/dz to dL/dmean2d.
  slot[kSlotMeanX] =
      -2.0f * (a * total[kSumQdx] + b * total[kSumQdy]) - gs.gx[j] * total[kSlotDepth];
  slot[kSlotMeanY] =
      -2.0f * (b * total[kSumQdx] + c * total[kSumQdy]) - gs.gy[j] * total[kSlotDepth];
  slot[kSlotConicA] = total[kSumQdxdx];
  slot[kSlotConicB] = 2.0f * total[kSumQdxdy];
  slot[kSlotConicC] = total[kSumQdydy];
  for (int k = kSlotOpacity; k < kGradSlotSize; ++k) slot[k] = total[k];
}

/// The tile loop, L pixels per segment (rasterize.hpp).
template <int L>
void tile_backward(const TileContext& ctx, int tile, const RenderGradInput& grad_in,
                   const RenderOutput& out, TileScratch& s, float* slots) {
  const int x_org = (tile % ctx.tiles_x) * kTileSize, y_org = (tile / ctx.tiles_x) * kTileSize;
  const int begin = ctx.tile_start[tile], n = ctx.tile_start[tile + 1] - begin;
  const int max_last = init_tile_pixels<L>(ctx, x_org, y_org, grad_in, out, s);
  for (int j = max_last; j < n; ++j) {
    std::fill_n(slots + static_cast<size_t>(ctx.tile_entry[begin + j]) * kGradSlotSize,
                kGradSlotSize, 0.0f);
  }
  if (max_last == 0) return;
  TileGaussians& gs = s.gs;
  gs.load(ctx, tile);
  for (int j = max_last - 1; j >= 0; --j) {
    alignas(32) LaneSums<L> sum = {};
    for (int row = gs.y0[j]; row <= gs.y1[j]; ++row) {
      const float dy = static_cast<float>(y_org + row) - gs.my[j];
      for (int seg = gs.x0[j] / L; seg <= gs.x1[j] / L; ++seg) {
        const int base = row * kTileSize + seg * L;
        if (j >= s.seg_count[base / L]) continue;
        const float px0 = static_cast<float>(x_org + seg * L);
        backward_segment<L>(gs, j, base, px0, dy, ctx.alpha_max, s, sum);
      }
    }
    reduce_lanes<L>(gs, j, sum,
                    slots + static_cast<size_t>(ctx.tile_entry[begin + j]) * kGradSlotSize);
  }
}

// Blend::kSurface (rasterizer.hpp). With O = 1 - P, P = prod(1 - alpha_i) over the members,
// Cm = sum(alpha_i c_i) / W, Dm = sum(alpha_i z_i) / W, W = sum(alpha_i), and the outputs
// C = O Cm + P bg, D = O Dm, O: for member i
//   dL/dc_i = u alpha_i v_C,  dL/dz_i = u alpha_i v_D,  u = O / W,
//   dL/dalpha_i = u (v_C . c_i + v_D z_i) - m + K P / (1 - alpha_i),
//   m = u (v_C . Cm + v_D Dm),  K = v_C . (Cm - bg) + v_D Dm + v_O.
// Per pixel: acc[0..3] = v_C, v_D; aux[0] = u; aux[1] = m; T = K P; first / last = the members'
// list range; surface_z = z_s.

/// Loads the per-pixel terms above for the tile; returns the largest `last`.
template <int L>
int init_surface_pixels(const TileContext& ctx, int x_org, int y_org, const RenderGradInput& in,
                        const RenderOutput& out, TileScratch& s, float* zs) {
  int max_last = 0;
  for (int seg = 0; seg < kTilePixels / L; ++seg) {
    int32_t seg_max = 0;
    for (int l = 0; l < L; ++l) {
      const int p = seg * L + l;
      const int x = x_org + p % kTileSize, y = y_org + p / kTileSize;
      const bool inside = x < ctx.width && y < ctx.height;
      const int i = inside ? y * ctx.width + x : 0;
      const float o = inside ? out.alpha[i] : 0.0f, w = inside ? out.surface_weight[i] : 0.0f;
      const bool covered = o > 0.0f && w > 0.0f;
      s.last[p] = inside && covered ? out.last_contributor[i] : 0;
      s.first[p] = inside ? out.surface_first[i] : 0;
      zs[p] = inside ? out.surface_depth[i] : 0.0f;
      float v_c[3], c_mean[3];
      for (int k = 0; k < 3; ++k) {
        v_c[k] = inside && in.v_color != nullptr ? in.v_color[3 * i + k] : 0.0f;
        c_mean[k] = covered ? (out.color[3 * i + k] - (1.0f - o) * ctx.background[k]) / o : 0.0f;
        s.acc[k][p] = v_c[k];
      }
      const float v_d = inside && in.v_depth != nullptr ? in.v_depth[i] : 0.0f;
      const float v_o = inside && in.v_alpha != nullptr ? in.v_alpha[i] : 0.0f;
      const float d_mean = covered ? out.depth[i] / o : 0.0f;
      s.acc[3][p] = v_d;
      const float u = covered ? o / w : 0.0f;
      float vc_cm = 0.0f, vc_bg = 0.0f;
      for (int k = 0; k < 3; ++k) {
        vc_cm += v_c[k] * c_mean[k];
        vc_bg += v_c[k] * ctx.background[k];
      }
      s.aux[0][p] = u;
      s.aux[1][p] = u * (vc_cm + v_d * d_mean);
      s.T[p] = (vc_cm - vc_bg + v_d * d_mean + v_o) * (1.0f - o);
      seg_max = std::max(seg_max, s.last[p]);
    }
    s.seg_count[seg] = seg_max;
    max_last = std::max<int>(max_last, seg_max);
  }
  return max_last;
}

/// Gaussian j of the tile over one segment of L pixels: its gradients from the pixels whose
/// surface it is a member of, added to sum.
template <int L>
void surface_backward_segment(const TileGaussians& gs, int j, int base, float px0, float dy,
                              float alpha_max, const TileScratch& s, const float* zs_tile,
                              LaneSums<L>& sum) {
  const float mx = gs.mx[j], a = gs.a[j], op = gs.op[j], q_max = gs.q_max[j];
  const float b2dy = 2.0f * gs.b[j] * dy, dy2 = dy * dy, cdy2 = gs.c[j] * dy2;
  const float cr = gs.r[j], cg = gs.g[j], cb = gs.bl[j];
  const float z_row = gs.z[j] + gs.gy[j] * dy, gx = gs.gx[j];
  const float* kp = s.T + base;
  const float* u = s.aux[0] + base;
  const float* m = s.aux[1] + base;
  const float* vr = s.acc[0] + base;
  const float* vg = s.acc[1] + base;
  const float* vb = s.acc[2] + base;
  const float* vd = s.acc[3] + base;
  const float* zs = zs_tile + base;
  const int32_t* first = s.first + base;
  const int32_t* last = s.last + base;
  for (int l = 0; l < L; ++l) {
    const float dx = (px0 + static_cast<float>(l)) - mx;
    const float q = quad_form(a, b2dy, cdy2, dx);
    const float gauss = exp_nonpositive(-0.5f * q);
    const float raw = op * gauss;
    const float alpha = std::min(alpha_max, raw);
    const float z = z_row + gx * dx;
    const float band = surface_band(zs[l]);
    const bool member =
        (q <= q_max) & (j >= first[l]) & (j < last[l]) & !(z < zs[l] - band) & !(z > zs[l] + band);
    const float w = member ? u[l] * alpha : 0.0f;
    const float k = vr[l] * cr + vg[l] * cg + vb[l] * cb + vd[l] * z;
    const float v_alpha = u[l] * k - m[l] + kp[l] / (1.0f - alpha);
    const float v_op = (member & (raw <= alpha_max)) ? v_alpha * gauss : 0.0f;
    add_lane_gradients<L>(sum, l, w, vr[l], vg[l], vb[l], vd[l], v_op, op, dx, dy, dy2);
  }
}

/// The Blend::kSurface tile loop, L pixels per segment (any order: members add, nothing is
/// composited).
template <int L>
void tile_backward_surface(const TileContext& ctx, int tile, const RenderGradInput& grad_in,
                           const RenderOutput& out, TileScratch& s, float* slots) {
  const int x_org = (tile % ctx.tiles_x) * kTileSize, y_org = (tile / ctx.tiles_x) * kTileSize;
  const int begin = ctx.tile_start[tile], n = ctx.tile_start[tile + 1] - begin;
  float* zs = s.surface_z;
  const int max_last = init_surface_pixels<L>(ctx, x_org, y_org, grad_in, out, s, zs);
  for (int j = max_last; j < n; ++j) {
    std::fill_n(slots + static_cast<size_t>(ctx.tile_entry[begin + j]) * kGradSlotSize,
                kGradSlotSize, 0.0f);
  }
  if (max_last == 0) return;
  TileGaussians& gs = s.gs;
  gs.load(ctx, tile);
  for (int j = 0; j < max_last; ++j) {
    alignas(32) LaneSums<L> sum = {};
    for (int row = gs.y0[j]; row <= gs.y1[j]; ++row) {
      const float dy = static_cast<float>(y_org + row) - gs.my[j];
      for (int seg = gs.x0[j] / L; seg <= gs.x1[j] / L; ++seg) {
        const int base = row * kTileSize + seg * L;
        if (j >= s.seg_count[base / L]) continue;
        const float px0 = static_cast<float>(x_org + seg * L);
        surface_backward_segment<L>(gs, j, base, px0, dy, ctx.alpha_max, s, zs, sum);
      }
    }
    reduce_lanes<L>(gs, j, sum,
                    slots + static_cast<size_t>(ctx.tile_entry[begin + j]) * kGradSlotSize);
  }
}

SPLATMAP_TILE_FLATTEN void tile_backward_surface_portable(const TileContext& ctx, int tile,
                                                          const RenderGradInput& grad_in,
                                                          const RenderOutput& out, TileScratch& s,
                                                          float* slots) {
  tile_backward_surface<kLanes>(ctx, tile, grad_in, out, s, slots);
}

#if SPLATMAP_TILE_AVX2
SPLATMAP_TILE_AVX2_TARGET void tile_backward_surface_avx2(const TileContext& ctx, int tile,
                                                          const RenderGradInput& grad_in,
                                                          const RenderOutput& out, TileScratch& s,
                                                          float* slots) {
  tile_backward_surface<kLanes>(ctx, tile, grad_in, out, s, slots);
}
#endif

SPLATMAP_TILE_FLATTEN void tile_backward_portable(const TileContext& ctx, int tile,
                                                  const RenderGradInput& grad_in,
                                                  const RenderOutput& out, TileScratch& s,
                                                  float* slots) {
  tile_backward<kLanes>(ctx, tile, grad_in, out, s, slots);
}

#if SPLATMAP_TILE_AVX2
// AVX2 encoding, kLanes wide: at kAvx2Lanes the 12 lane sums per pixel group (LaneSums) outgrow
// the 16 vector registers and it measured slower than the portable kernel (splatmap_bench_raster).
SPLATMAP_TILE_AVX2_TARGET void tile_backward_avx2(const TileContext& ctx, int tile,
                                                  const RenderGradInput& grad_in,
                                                  const RenderOutput& out, TileScratch& s,
                                                  float* slots) {
  tile_backward<kLanes>(ctx, tile, grad_in, out, s, slots);
}
#endif

}  // namespace

void rasterize_tile_backward(const TileContext& ctx, int tile, const RenderGradInput& grad_in,
                             const RenderOutput& out, TileScratch& s, float* slots) {
#if SPLATMAP_TILE_AVX2
  if (ctx.avx2 && ctx.surface) {
    tile_backward_surface_avx2(ctx, tile, grad_in, out, s, slots);
    return;
  }
#endif
  if (ctx.surface) {
    tile_backward_surface_portable(ctx, tile, grad_in, out, s, slots);
    return;
  }
#if SPLATMAP_TILE_AVX2
  if (ctx.avx2) {
    tile_backward_avx2(ctx, tile, grad_in, out, s, slots);
    return;
  }
#endif
  tile_backward_portable(ctx, tile, grad_in, out, s, slots);
}

}  // namespace splatmap::raster
