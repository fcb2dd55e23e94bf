#pragma once
// Buffers of one Rasterizer, kept between calls so steady-state renders do not allocate.
// Internal to core/raster.

#include <atomic>
#include <vector>

#include "core/common/parallel_for.hpp"
#include "core/raster/binning.hpp"
#include "core/raster/projection.hpp"
#include "core/raster/rasterize.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap::raster {

/// Everything one render keeps for its backward and for the next render.
struct RasterWorkspace {
  // Set by forward() for backward().
  const GaussianMap* map = nullptr;
  ViewParams view;
  TileContext ctx;
  int num_tiles = 0;

  std::vector<int32_t> active;          // [M] Gaussians in use, increasing index
  std::vector<ProjectedGaussian> proj;  // [N] data for the pixel loops (valid where listed)
  std::vector<SupportEllipse> ellipse;  // [N] support ellipse (valid where listed)
  TileBins bins;                        // tile entries and per-tile depth-ordered lists
  std::vector<int32_t> visible_ids;     // [V] listed Gaussians, sorted by depth
  std::vector<int32_t> listed_ids;      // [V] listed Gaussians, increasing index
  DepthSortBuffers sort_buffers;
  std::vector<uint8_t> pixel_selected;    // [H, W] (pixel subset only)
  std::vector<float> contribution_slots;  // [E] by tile-list position
  std::vector<float> grad_slots;          // [E, kGradSlotSize] by tile-list position
  std::vector<TileScratch> scratch;       // [num_threads]
  std::vector<double> pose_blocks;        // [blocks, 6]
  RenderOutput out;
};

struct Rasterizer::Workspace : RasterWorkspace {};

/// Calls fn(tile, worker) for every tile, handing tiles to workers as they become free. The
/// results of a tile do not depend on which worker ran it.
template <class Fn>
void for_each_tile_dynamic(int num_tiles, int num_threads, Fn&& fn) {
  std::atomic<int> next{0};
  parallel_for_chunks(num_threads, num_threads, [&](int64_t, int64_t, int worker) {
    for (int t = next.fetch_add(1, std::memory_order_relaxed); t < num_tiles;
         t = next.fetch_add(1, std::memory_order_relaxed)) {
      fn(t, worker);
    }
  });
}

}  // namespace splatmap::raster
