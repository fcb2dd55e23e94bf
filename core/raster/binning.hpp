#pragma once
// Stage 3 of the rasterizer: tile binning. A Gaussian's support is the ellipse
// d^T conic d <= q_max (q_max = 2 ln(o / alpha_min)); it is listed in exactly the tiles whose pixel
// rectangle the ellipse intersects (exact convex test), and each tile's list is in increasing
// depth (ties: lower index first). No VJP: binning is piecewise constant.

#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#include "core/common/executor.hpp"

namespace splatmap::raster {

/// Support ellipse of one projected Gaussian, in pixels.
struct SupportEllipse {
  double mx = 0, my = 0;       ///< centre (mean2d)
  double a = 0, b = 0, c = 0;  ///< conic: q = a dx^2 + 2 b dx dy + c dy^2
  double q_max = 0;            ///< support bound on q
};

/// Inclusive pixel rectangle.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x0 > x1 || y0 > y1; }
};

/// Pixels of the image inside the ellipse's bounding box (half-extents sqrt(q_max * Sigma2d_ii)).
PixelRect support_pixel_rect(const SupportEllipse& e, double cov_xx, double cov_yy, int width,
                             int height);

/// True if the ellipse intersects the rectangle [x0, x1] x [y0, y1] (pixel coordinates).
bool ellipse_hits_rect(const SupportEllipse& e, double x0, double y0, double x1, double y1);

/// Calls fn(tile_index) for the tiles (row-major) hit by the ellipse inside `rect`; returns count.
template <class Fn>
int for_each_hit_tile(const SupportEllipse& e, const PixelRect& rect, int tile_size, int tiles_x,
                      Fn&& fn) {
  int count = 0;
  for (int ty = rect.y0 / tile_size; ty <= rect.y1 / tile_size; ++ty) {
    for (int tx = rect.x0 / tile_size; tx <= rect.x1 / tile_size; ++tx) {
      const double x0 = tx * tile_size, y0 = ty * tile_size;
      if (!ellipse_hits_rect(e, x0, y0, x0 + tile_size - 1, y0 + tile_size - 1)) continue;
      fn(ty * tiles_x + tx);
      ++count;
    }
  }
  return count;
}

/// Tile entries of the listed Gaussians (grouped by Gaussian, tiles in row-major order within a
/// Gaussian) and the per-tile lists built from them.
struct TileBins {
  std::vector<int32_t> entry_offset;  // [N + 1] entries of Gaussian g: [offset[g], offset[g + 1])
  std::vector<int32_t> entry_tile;    // [E] tile of each entry
  std::vector<int32_t> tile_start;    // [tiles + 1] list of tile t: [start[t], start[t + 1])
  std::vector<int32_t> tile_gauss;    // [E] Gaussian at each tile-list position
  std::vector<int32_t> tile_entry;    // [E] entry (index into entry_tile) at each position
  std::vector<int32_t> chunk_cursor;  // [threads, tiles] scratch

  /// Fills tile_start, tile_gauss and tile_entry, appending Gaussians in `depth_order` so each
  /// tile's list is in that order (the same for any thread count).
  void build_tile_lists(std::span<const int32_t> depth_order, int num_tiles, Executor& ex);
};

/// Buffers of sort_by_depth(): the caller fills `keys` [V] with depth_key() of each id.
struct DepthSortBuffers {
  std::vector<uint32_t> keys, keys_tmp;
  std::vector<int32_t> ids_tmp;
  std::vector<uint32_t> hist;  // [passes, buckets] digit counts
};

/// Sort key of a positive depth: positive floats order like their bit patterns.
inline uint32_t depth_key(float depth_m) { return std::bit_cast<uint32_t>(depth_m); }

/// Sorts `ids` [V] stably by buf.keys (LSD radix sort); `ids` must come in increasing order so
/// equal depths keep the lower index first.
void sort_by_depth(std::vector<int32_t>& ids, DepthSortBuffers& buf);

}  // namespace splatmap::raster
