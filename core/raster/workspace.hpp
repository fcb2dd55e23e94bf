#pragma once
// Buffers of one Rasterizer, kept between calls so steady-state renders do not allocate.
// Internal to core/raster.

#include <memory>
#include <vector>

#include "core/common/executor.hpp"
#include "core/raster/binning.hpp"
#include "core/raster/projection.hpp"
#include "core/raster/rasterize.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap::raster {

/// Hit tiles of one Gaussian remembered by the projection (when it has at most kCachedTiles),
/// so filling the tile entries does not test the ellipse again.
inline constexpr int kCachedTiles = 4;
struct CachedTiles {
  int32_t tile[kCachedTiles];
};

/// Everything one render keeps for its backward and for the next render.
struct RasterWorkspace {
  // Set by forward() for backward().
  const GaussianMap* map = nullptr;
  ViewParams view;            // double, for the backward VJPs
  ViewParamsT<float> view_f;  // float, for the forward projection
  TileContext ctx;
  int num_tiles = 0;

  std::vector<int32_t> active;            // [M] Gaussians in use, increasing index
  std::vector<ProjectedGaussian> proj;    // [N] data for the pixel loops (valid where listed)
  std::vector<SupportEllipse> ellipse;    // [N] support ellipse (valid where listed)
  std::vector<CachedTiles> cached_tiles;  // [N] first hit tiles (valid where listed)
  TileBins bins;                          // tile entries and per-tile depth-ordered lists
  std::vector<int32_t> visible_ids;       // [V] listed Gaussians, sorted by depth
  std::vector<int32_t> listed_ids;        // [V] listed Gaussians, increasing index
  DepthSortBuffers sort_buffers;
  std::vector<uint8_t> pixel_selected;    // [H, W] (pixel subset only)
  std::vector<float> contribution_slots;  // [E] by entry (Gaussian-major)
  std::vector<float> grad_slots;          // [E, kGradSlotSize] by entry (Gaussian-major)
  std::vector<TileScratch> scratch;       // [>= ex.concurrency()], see scratch_for()
  std::vector<double> pose_blocks;        // [blocks, 6]
  RenderOutput out;
  Executor* executor = nullptr;  // given to the Rasterizer (core starts no threads)

  /// One scratch per worker of `ex`, grown if the executor has grown since the last pass (an
  /// ExecutorRef lent a larger pool).
  std::vector<TileScratch>& scratch_for(const Executor& ex) {
    const auto workers = static_cast<size_t>(ex.concurrency());
    if (scratch.size() < workers) scratch.resize(workers);
    return scratch;
  }
};

struct Rasterizer::Workspace : RasterWorkspace {};

/// Gaussians per dynamically scheduled work item of the per-Gaussian loops.
inline constexpr int64_t kGaussianBlock = 256;

}  // namespace splatmap::raster
