#pragma once
// Stage 4 of the rasterizer: per-tile alpha compositing (forward) and its per-pixel backward.
// Each tile is processed by one thread; its Gaussians are first copied to contiguous arrays
// (structure of arrays) and pixels are processed kLanes at a time (half a tile row) in loops
// that GCC auto-vectorises. Two builds of those loops (TileKernel, rasterizer.hpp): the portable
// one, kLanes at a time for the target's baseline ISA (SSE2 on x86-64, NEON on arm64), and on
// x86-64 an AVX2 one (forward kAvx2Lanes at a time, backward kLanes: see rasterize_backward.cpp),
// compiled from the same templates with the AVX2 target attribute and picked at run time
// (TileContext::avx2). The per-pixel operations are the same in both (no FP contraction), so
// images and gradients are bit-identical; only the forward's per-Gaussian contribution sums are
// grouped differently. Per-(tile, Gaussian) results go to the slot of that
// entry, stored Gaussian-major (ctx.tile_entry), so the caller sums each Gaussian's slots
// contiguously in tile order and nothing depends on the thread count.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/raster/rasterizer.hpp"

// The AVX2 kernel exists on x86-64 with GCC or Clang: the same template code under the AVX2
// target attribute, flattened so no default-ISA copy of a helper is called from it.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SPLATMAP_TILE_AVX2 1
#define SPLATMAP_TILE_AVX2_TARGET __attribute__((target("avx2,fma"), flatten))
#else
#define SPLATMAP_TILE_AVX2 0
#endif
#if defined(__GNUC__) || defined(__clang__)
#define SPLATMAP_TILE_FLATTEN __attribute__((flatten))
#else
#define SPLATMAP_TILE_FLATTEN
#endif

namespace splatmap::raster {

inline constexpr int kLanes = 4;      ///< pixels per SIMD segment, portable kernel
inline constexpr int kAvx2Lanes = 8;  ///< pixels per SIMD segment, AVX2 kernel
inline constexpr int kSegsPerRow = kTileSize / kLanes;     ///< segments per tile row
inline constexpr int kTilePixels = kTileSize * kTileSize;  ///< pixels per tile
inline constexpr int kTileSegs = kTilePixels / kLanes;     ///< segments per tile (most: portable)

/// Backward slot layout: floats per list entry, dL/d(2D quantities) of one Gaussian in one tile.
enum GradSlot : int {
  kSlotMeanX,
  kSlotMeanY,  // dL/dmean2d
  kSlotConicA,
  kSlotConicB,
  kSlotConicC,   // dL/d(a, b, c), q = a dx^2 + 2 b dx dy + c dy^2
  kSlotOpacity,  // dL/do (after the sigmoid)
  kSlotColorR,
  kSlotColorG,
  kSlotColorB,  // dL/dc (after the clamp)
  kSlotDepth,   // dL/dz
  kSlotSlopeX,
  kSlotSlopeY,  // dL/dg, the per-pixel depth slope (projection.hpp, depth_slope)
  kGradSlotSize
};

/// One projected Gaussian as the pixel loops use it; one cache line, so gathering a tile's list
/// touches one line per entry.
struct alignas(64) ProjectedGaussian {
  float mx, my;            ///< mean2d, pixels
  float a, b, c;           ///< conic: q = a dx^2 + 2 b dx dy + c dy^2
  float opacity;           ///< o = sigmoid(logit)
  float q_max;             ///< support bound 2 ln(o / alpha_min)
  float r, g, bl;          ///< colour max(0, 0.5 + C0 sh_dc)
  float depth;             ///< z in the camera, m
  float gx, gy;            ///< depth slope: z(u) = depth + gx dx + gy dy, m per px
  int16_t x0, y0, x1, y1;  ///< support bounding box in image pixels (inclusive)
};
static_assert(sizeof(ProjectedGaussian) == 64);

/// Read-only inputs shared by all tiles of one render.
struct TileContext {
  const ProjectedGaussian* proj = nullptr;  // [N] by map index
  const int32_t* tile_start = nullptr;      // [tiles + 1] list range of each tile
  const int32_t* tile_gauss = nullptr;      // [E] Gaussian index at each list position
  const int32_t* tile_entry = nullptr;      // [E] entry index (Gaussian-major) at each position
  const float* radius_px = nullptr;         // [N] support radius (RenderOutput::radius_px)
  const uint8_t* pixel_selected = nullptr;  // [H, W] 1 = render; nullptr = all pixels
  int width = 0, height = 0, tiles_x = 0;
  float alpha_max = 0, transmittance_min = 0;
  float background[3] = {0, 0, 0};
  bool avx2 = false;     // the AVX2 kernel (only where tile_kernel_available(TileKernel::kAvx2))
  bool surface = false;  // Blend::kSurface (portable loop, forward only)
};

/// One tile's Gaussians as contiguous arrays (entry order = depth order).
struct TileGaussians {
  std::vector<float> mx, my, a, b, c, op, q_max, r, g, bl, z, gx, gy;  // [n]
  std::vector<float> reach;             // [n] half the support box's larger side + 1, px
  std::vector<int32_t> x0, x1, y0, y1;  // [n] support bbox in tile pixels, clipped to the tile

  void load(const TileContext& ctx, int tile);
  int size() const { return static_cast<int>(mx.size()); }
};

/// Per-thread scratch for one tile at a time.
struct TileScratch {
  TileGaussians gs;
  alignas(64) float T[kTilePixels];        // transmittance
  alignas(64) float acc[4][kTilePixels];   // forward: R, G, B, depth; backward: v_R, v_G, v_B, v_D
  alignas(64) float aux[2][kTilePixels];   // backward: v_O and the back-to-front sum P
  alignas(64) int32_t alive[kTilePixels];  // forward: still compositing
  alignas(64) int32_t last[kTilePixels];   // list entries up to the last added one
  alignas(64) int32_t solid[kTilePixels];  // Blend::kSurface forward: the surface is solid
  alignas(64) int32_t first[kTilePixels];  // Blend::kSurface: entry that last started it
  alignas(64) float surface_z[kTilePixels];  // Blend::kSurface backward: its depth z_s
  int32_t seg_count[kTileSegs];              // forward: alive pixels; backward: max of last
};

/// Composites one tile; writes its pixels of `out` and contribution[e] = sum of alpha * T of
/// each entry e (ctx.tile_entry of a list position) of the tile.
void rasterize_tile_forward(const TileContext& ctx, int tile, TileScratch& s, RenderOutput& out,
                            float* contribution);  // contribution: [E]

/// Backward of one tile: slots[e * kGradSlotSize + k] for each entry e of the tile.
void rasterize_tile_backward(const TileContext& ctx, int tile, const RenderGradInput& grad_in,
                             const RenderOutput& out, TileScratch& s,
                             float* slots);  // slots: [E, kGradSlotSize]

/// q = a dx^2 + 2 b dx dy + c dy^2 as (a dx + 2 b dy) dx + c dy^2, with the per-row terms
/// b2dy = 2 b dy and cdy2 = c dy^2; forward and backward use this same expression.
/// Surface depth of a pixel with no surface yet (finite, so the band arithmetic stays finite).
inline constexpr float kNoSurface = 1e30f;
/// The band of Blend::kSurface around a surface at depth z, metres.
inline float surface_band(float z) { return std::max(kSurfaceBandMinM, kSurfaceBandRel * z); }

inline float quad_form(float a, float b2dy, float cdy2, float dx) {
  return (a * dx + b2dy) * dx + cdy2;
}

}  // namespace splatmap::raster
