#pragma once
// Gaussian maps on disk as 3D Gaussian Splatting PLY files (see core/map/ply_codec.hpp).

#include <filesystem>

#include "core/common/status.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap {

/// Validates `map` and writes it atomically (temp file + fsync + rename) to `path`.
Status write_ply_file(const std::filesystem::path& path, const GaussianMap& map);

/// Reads and decodes a PLY file; errors name the path.
Result<GaussianMap> read_ply_file(const std::filesystem::path& path);

}  // namespace splatmap
