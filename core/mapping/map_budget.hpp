#pragma once
// The memory cap of the map (map_budget.*). The bytes that grow with the map are counted as
//   map copies   kMapCopies x the map's arrays (the mapper's map, the map published to tracking
//                and the spare publication buffer: slam_pipeline.hpp)
//   optimiser    the Adam state (moments and step counts)
//   rasterizers  the mapping rasterizer's workspace as measured, twice (tracking renders the
//                same map at the same resolution)
//   keyframes    the window's keyframe images
// A cap in bytes becomes a cap in Gaussians through the measured bytes per Gaussian of the
// first three. Compaction starts when the map reaches high_water x cap, or before a keyframe
// whose expansion could take it past the cap, and brings it down to low_water x cap; if
// compaction cannot (method none), expansion is throttled: Gaussians beyond the cap are not
// added (counted).

#include <cstdint>

#include "core/common/status.hpp"

namespace splatmap {

/// Copies of the map the pipeline holds (mapper, published, spare).
inline constexpr int kMapCopies = 3;

struct MapBudgetConfig {
  int64_t max_gaussians = 150000;  ///< cap on the map's Gaussians; 0 = none
  int64_t max_bytes = 0;           ///< cap on the bytes that grow with the map; 0 = none
  double high_water = 0.9;         ///< compaction starts at this fraction of the cap, (0, 1]
  double low_water = 0.7;          ///< ... and compacts down to this fraction, (0, high_water)

  /// Checks the fields; the error names the field (prefix "map_budget.") and its bound.
  Status validate() const;
};

/// Bytes that grow with the map, by owner (header comment).
struct MapMemory {
  int64_t map_copies = 0;
  int64_t optimizer = 0;
  int64_t rasterizers = 0;
  int64_t keyframes = 0;
  int64_t total() const { return map_copies + optimizer + rasterizers + keyframes; }
};

}  // namespace splatmap
