#include <algorithm>

#include "core/raster/fast_exp.hpp"
#include "core/raster/rasterize.hpp"

namespace splatmap::raster {
namespace {

/// Entries ahead that TileGaussians::load prefetches (covers a memory latency at its pace).
constexpr int kLoadPrefetch = 8;

/// Cache hint (GCC / Clang on any target); a no-op elsewhere. Never changes results.
inline void prefetch(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

/// Composites Gaussian j of the tile onto one segment of L pixels, adding alpha * T to
/// contrib [L]; returns the number of lanes still alive.
template <int L>
int forward_segment(const TileGaussians& gs, int j, int base, float px0, float dy, float alpha_max,
                    float transmittance_min, TileScratch& s, float* contrib) {
  const float mx = gs.mx[j], a = gs.a[j], op = gs.op[j], q_max = gs.q_max[j];
  const float b2dy = 2.0f * gs.b[j] * dy, cdy2 = gs.c[j] * dy * dy;
  const float cr = gs.r[j], cg = gs.g[j], cb = gs.bl[j];
  const float z_row = gs.z[j] + gs.gy[j] * dy, gx = gs.gx[j];  // per-pixel depth, this row
  const int32_t next_last = j + 1;
  float* T = s.T + base;
  float* R = s.acc[0] + base;
  float* G = s.acc[1] + base;
  float* B = s.acc[2] + base;
  float* D = s.acc[3] + base;
  int32_t* alive = s.alive + base;
  int32_t* last = s.last + base;
  int32_t n_alive = 0;
  for (int l = 0; l < L; ++l) {
    const float dx = (px0 + static_cast<float>(l)) - mx;
    const float q = quad_form(a, b2dy, cdy2, dx);
    const float alpha = std::min(alpha_max, op * exp_nonpositive(-0.5f * q));
    const bool in = (q <= q_max) & (alive[l] != 0);
    const float t_next = T[l] * (1.0f - alpha);
    const bool stop = in & (t_next < transmittance_min);
    const bool add = in & !stop;
    const float w = add ? alpha * T[l] : 0.0f;
    R[l] += w * cr;
    G[l] += w * cg;
    B[l] += w * cb;
    D[l] += w * (z_row + gx * dx);
    contrib[l] += w;
    T[l] = add ? t_next : T[l];
    last[l] = add ? next_last : last[l];
    alive[l] &= static_cast<int32_t>(stop) - 1;  // mask form: a select here blocks vectorising
    n_alive += alive[l];
  }
  return n_alive;
}

/// Sets up the tile's pixel state; returns the number of segments (of L pixels) with a pixel to
/// render.
template <int L>
int init_tile_pixels(const TileContext& ctx, int x_org, int y_org, TileScratch& s) {
  int live_segs = 0;
  for (int seg = 0; seg < kTilePixels / L; ++seg) {
    int32_t n = 0;
    for (int l = 0; l < L; ++l) {
      const int p = seg * L + l;
      const int x = x_org + p % kTileSize, y = y_org + p / kTileSize;
      const bool inside = x < ctx.width && y < ctx.height;
      const bool selected =
          inside && (ctx.pixel_selected == nullptr || ctx.pixel_selected[y * ctx.width + x]);
      s.alive[p] = selected ? 1 : 0;
      s.T[p] = 1.0f;
      s.acc[0][p] = s.acc[1][p] = s.acc[2][p] = s.acc[3][p] = 0.0f;
      s.last[p] = 0;
      n += s.alive[p];
    }
    s.seg_count[seg] = n;
    live_segs += n > 0 ? 1 : 0;
  }
  return live_segs;
}

void write_tile_pixels(const TileContext& ctx, int x_org, int y_org, const TileScratch& s,
                       RenderOutput& out) {
  for (int p = 0; p < kTilePixels; ++p) {
    const int x = x_org + p % kTileSize, y = y_org + p / kTileSize;
    if (x >= ctx.width || y >= ctx.height) continue;
    const int i = y * ctx.width + x;
    const bool selected = ctx.pixel_selected == nullptr || ctx.pixel_selected[i];
    const float t = selected ? s.T[p] : 0.0f;
    for (int k = 0; k < 3; ++k) {
      out.color[3 * i + k] = selected ? s.acc[k][p] + t * ctx.background[k] : 0.0f;
    }
    out.depth[i] = selected ? s.acc[3][p] : 0.0f;
    out.alpha[i] = selected ? 1.0f - t : 0.0f;
    out.final_transmittance[i] = t;
    out.last_contributor[i] = selected ? s.last[p] : 0;
  }
}

}  // namespace

void TileGaussians::load(const TileContext& ctx, int tile) {
  const int begin = ctx.tile_start[tile], n = ctx.tile_start[tile + 1] - begin;
  for (auto* v : {&mx, &my, &a, &b, &c, &op, &q_max, &r, &g, &bl, &z, &gx, &gy, &reach}) {
    v->resize(n);
  }
  for (auto* v : {&x0, &x1, &y0, &y1}) v->resize(n);
  const int x_org = (tile % ctx.tiles_x) * kTileSize, y_org = (tile / ctx.tiles_x) * kTileSize;
  for (int j = 0; j < n; ++j) {
    // The gather is random in the map order: fetch a few entries ahead (a hint; no effect on
    // results).
    if (j + kLoadPrefetch < n) prefetch(&ctx.proj[ctx.tile_gauss[begin + j + kLoadPrefetch]]);
    const ProjectedGaussian& p = ctx.proj[ctx.tile_gauss[begin + j]];
    mx[j] = p.mx;
    my[j] = p.my;
    a[j] = p.a;
    b[j] = p.b;
    c[j] = p.c;
    op[j] = p.opacity;
    q_max[j] = p.q_max;
    r[j] = p.r;
    g[j] = p.g;
    bl[j] = p.bl;
    z[j] = p.depth;
    gx[j] = p.gx;
    gy[j] = p.gy;
    reach[j] = ctx.radius_px[ctx.tile_gauss[begin + j]];
    x0[j] = std::max(int{p.x0} - x_org, 0);
    y0[j] = std::max(int{p.y0} - y_org, 0);
    x1[j] = std::min(int{p.x1} - x_org, kTileSize - 1);
    y1[j] = std::min(int{p.y1} - y_org, kTileSize - 1);
  }
}

namespace {

/// The tile loop, L pixels per segment (rasterize.hpp).
template <int L>
void tile_forward(const TileContext& ctx, int tile, TileScratch& s, RenderOutput& out,
                  float* contribution) {
  const int x_org = (tile % ctx.tiles_x) * kTileSize, y_org = (tile / ctx.tiles_x) * kTileSize;
  const int begin = ctx.tile_start[tile];
  int live_segs = init_tile_pixels<L>(ctx, x_org, y_org, s);
  TileGaussians& gs = s.gs;
  gs.load(ctx, tile);
  const int n = gs.size();
  int j = 0;
  for (; j < n && live_segs > 0; ++j) {
    alignas(32) float lane_contrib[L] = {};
    for (int row = gs.y0[j]; row <= gs.y1[j]; ++row) {
      const float dy = static_cast<float>(y_org + row) - gs.my[j];
      for (int seg = gs.x0[j] / L; seg <= gs.x1[j] / L; ++seg) {
        const int base = row * kTileSize + seg * L;  // pixel of lane 0 in the tile
        int32_t& count = s.seg_count[base / L];
        if (count == 0) continue;
        const float px0 = static_cast<float>(x_org + seg * L);
        count = forward_segment<L>(gs, j, base, px0, dy, ctx.alpha_max, ctx.transmittance_min, s,
                                   lane_contrib);
        live_segs -= count == 0 ? 1 : 0;
      }
    }
    float sum = 0.0f;
    for (int l = 0; l < L; ++l) sum += lane_contrib[l];
    contribution[ctx.tile_entry[begin + j]] = sum;
  }
  for (; j < n; ++j) contribution[ctx.tile_entry[begin + j]] = 0.0f;
  write_tile_pixels(ctx, x_org, y_org, s, out);
}

// flatten: every call below is inlined, so the AVX2 build's whole loop is AVX2 code.
SPLATMAP_TILE_FLATTEN void tile_forward_portable(const TileContext& ctx, int tile, TileScratch& s,
                                                 RenderOutput& out, float* contribution) {
  tile_forward<kLanes>(ctx, tile, s, out, contribution);
}

#if SPLATMAP_TILE_AVX2
SPLATMAP_TILE_AVX2_TARGET void tile_forward_avx2(const TileContext& ctx, int tile, TileScratch& s,
                                                 RenderOutput& out, float* contribution) {
  tile_forward<kAvx2Lanes>(ctx, tile, s, out, contribution);
}
#endif

// Blend::kSurface (rasterizer.hpp). Per pixel: T = prod(1 - alpha) over the surface, acc[0..3]
// the alpha-weighted R, G, B and depth sums, aux[0] the sum of weights, aux[1] the surface depth
// (kNoSurface: none yet).

/// Adds Gaussian j of the tile to one segment of L pixels (branch-free, like forward_segment);
/// returns the number of lanes still alive.
template <int L>
int surface_segment(const TileGaussians& gs, int j, int base, float px0, float dy, float alpha_max,
                    TileScratch& s, float* contrib) {
  const float mx = gs.mx[j], a = gs.a[j], op = gs.op[j], q_max = gs.q_max[j];
  const float b2dy = 2.0f * gs.b[j] * dy, cdy2 = gs.c[j] * dy * dy;
  const float cr = gs.r[j], cg = gs.g[j], cb = gs.bl[j];
  const float z_row = gs.z[j] + gs.gy[j] * dy, gx = gs.gx[j];
  // Nearest per-pixel depth anywhere in this Gaussian's support.
  const float z_near = gs.z[j] - (std::abs(gx) + std::abs(gs.gy[j])) * gs.reach[j];
  const int32_t next_last = j + 1;
  float* T = s.T + base;
  float* R = s.acc[0] + base;
  float* G = s.acc[1] + base;
  float* B = s.acc[2] + base;
  float* D = s.acc[3] + base;
  float* W = s.aux[0] + base;
  float* Zs = s.aux[1] + base;
  int32_t* solid = s.solid + base;
  int32_t* first = s.first + base;
  int32_t* alive = s.alive + base;
  int32_t* last = s.last + base;
  int32_t n_alive = 0;
  for (int l = 0; l < L; ++l) {
    const float dx = (px0 + static_cast<float>(l)) - mx;
    const float q = quad_form(a, b2dy, cdy2, dx);
    const float alpha = std::min(alpha_max, op * exp_nonpositive(-0.5f * q));
    const float z = z_row + gx * dx;
    const int32_t live = alive[l];
    const float zs = Zs[l], t_old = T[l], w_old = W[l];
    const float r_old = R[l], g_old = G[l], b_old = B[l], d_old = D[l];
    const int32_t was_solid = solid[l], last_old = last[l], first_old = first[l];
    const float band = surface_band(zs);
    const bool in = (q <= q_max) & (live != 0);
    const bool none = zs >= kNoSurface;
    const bool strong = alpha >= kSurfaceSolidAlpha;
    const bool front = (z < zs - band);
    const bool behind = (z > zs + band);
    // The first splat starts the pixel's surface, a solid one clearly in front starts it again,
    // and so does a solid one behind a surface of weak splats only (edge spill in front of it).
    // Other splats in front (spill, floaters) and behind the band are left out.
    const bool restart = in & ((front & (strong | none)) | (behind & strong & (was_solid == 0)));
    const bool add = restart | (in & !front & !behind);
    const bool now_solid = (restart & strong) | ((!restart) & ((was_solid != 0) | (add & strong)));
    const float keep = restart ? 0.0f : 1.0f;
    const float w = add ? alpha : 0.0f;
    const float zs_new = restart ? z : zs;
    Zs[l] = zs_new;
    solid[l] = static_cast<int32_t>(now_solid);
    first[l] = restart ? j : first_old;
    T[l] = (t_old * keep + (1.0f - keep)) * (1.0f - w);
    W[l] = w_old * keep + w;
    R[l] = r_old * keep + w * cr;
    G[l] = g_old * keep + w * cg;
    B[l] = b_old * keep + w * cb;
    D[l] = d_old * keep + w * z;
    contrib[l] += w;
    last[l] = add ? next_last : last_old;
    // Solid, and this Gaussian lies behind the band even at its nearest per-pixel depth over its
    // support: the ones still to come (in centre-depth order) are taken to lie behind it too.
    const bool done = in & now_solid & (z_near > zs_new + surface_band(zs_new));
    alive[l] = live & (static_cast<int32_t>(done) - 1);  // mask form, as in forward_segment
    n_alive += alive[l];
  }
  return n_alive;
}

/// Blend::kSurface over one tile, L pixels per segment.
template <int L>
void tile_forward_surface(const TileContext& ctx, int tile, TileScratch& s, RenderOutput& out,
                          float* contribution) {
  const int x_org = (tile % ctx.tiles_x) * kTileSize, y_org = (tile / ctx.tiles_x) * kTileSize;
  const int begin = ctx.tile_start[tile];
  int live_segs = init_tile_pixels<L>(ctx, x_org, y_org, s);
  for (int p = 0; p < kTilePixels; ++p) {
    s.aux[0][p] = 0.0f;
    s.aux[1][p] = kNoSurface;
    s.solid[p] = 0;
    s.first[p] = 0;
  }
  TileGaussians& gs = s.gs;
  gs.load(ctx, tile);
  const int n = gs.size();
  int j = 0;
  for (; j < n && live_segs > 0; ++j) {
    alignas(32) float lane_contrib[L] = {};
    for (int row = gs.y0[j]; row <= gs.y1[j]; ++row) {
      const float dy = static_cast<float>(y_org + row) - gs.my[j];
      for (int seg = gs.x0[j] / L; seg <= gs.x1[j] / L; ++seg) {
        const int base = row * kTileSize + seg * L;
        int32_t& count = s.seg_count[base / L];
        if (count == 0) continue;
        const float px0 = static_cast<float>(x_org + seg * L);
        count = surface_segment<L>(gs, j, base, px0, dy, ctx.alpha_max, s, lane_contrib);
        live_segs -= count == 0 ? 1 : 0;
      }
    }
    float sum = 0.0f;
    for (int l = 0; l < L; ++l) sum += lane_contrib[l];
    contribution[ctx.tile_entry[begin + j]] = sum;
  }
  for (; j < n; ++j) contribution[ctx.tile_entry[begin + j]] = 0.0f;
  // Weighted means, scaled by the surface opacity (as composited outputs are).
  for (int p = 0; p < kTilePixels; ++p) {
    const float w = s.aux[0][p];
    const float o = w > 0.0f ? (1.0f - s.T[p]) / w : 0.0f;
    for (int k = 0; k < 4; ++k) s.acc[k][p] *= o;
  }
  write_tile_pixels(ctx, x_org, y_org, s, out);
  for (int p = 0; p < kTilePixels; ++p) {
    const int x = x_org + p % kTileSize, y = y_org + p / kTileSize;
    if (x >= ctx.width || y >= ctx.height) continue;
    const int i = y * ctx.width + x;
    const bool selected = ctx.pixel_selected == nullptr || ctx.pixel_selected[i];
    out.surface_first[i] = selected ? s.first[p] : 0;
    out.surface_depth[i] = selected ? s.aux[1][p] : 0.0f;
    out.surface_weight[i] = selected ? s.aux[0][p] : 0.0f;
  }
}

SPLATMAP_TILE_FLATTEN void tile_surface_portable(const TileContext& ctx, int tile, TileScratch& s,
                                                 RenderOutput& out, float* contribution) {
  tile_forward_surface<kLanes>(ctx, tile, s, out, contribution);
}

#if SPLATMAP_TILE_AVX2
SPLATMAP_TILE_AVX2_TARGET void tile_surface_avx2(const TileContext& ctx, int tile, TileScratch& s,
                                                 RenderOutput& out, float* contribution) {
  tile_forward_surface<kAvx2Lanes>(ctx, tile, s, out, contribution);
}
#endif

}  // namespace

void rasterize_tile_forward(const TileContext& ctx, int tile, TileScratch& s, RenderOutput& out,
                            float* contribution) {
#if SPLATMAP_TILE_AVX2
  if (ctx.avx2 && ctx.surface) {
    tile_surface_avx2(ctx, tile, s, out, contribution);
    return;
  }
#endif
  if (ctx.surface) {
    tile_surface_portable(ctx, tile, s, out, contribution);
    return;
  }
#if SPLATMAP_TILE_AVX2
  if (ctx.avx2) {
    tile_forward_avx2(ctx, tile, s, out, contribution);
    return;
  }
#endif
  tile_forward_portable(ctx, tile, s, out, contribution);
}

}  // namespace splatmap::raster
