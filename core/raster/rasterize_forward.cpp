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
  for (auto* v : {&mx, &my, &a, &b, &c, &op, &q_max, &r, &g, &bl, &z, &gx, &gy}) v->resize(n);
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

}  // namespace

void rasterize_tile_forward(const TileContext& ctx, int tile, TileScratch& s, RenderOutput& out,
                            float* contribution) {
#if SPLATMAP_TILE_AVX2
  if (ctx.avx2) {
    tile_forward_avx2(ctx, tile, s, out, contribution);
    return;
  }
#endif
  tile_forward_portable(ctx, tile, s, out, contribution);
}

}  // namespace splatmap::raster
