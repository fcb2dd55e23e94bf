#pragma once
// Atomic writes (temp file in the same folder + fsync + rename), so a crash mid-write never
// leaves a truncated file under the final name; trajectory files. Reads: drivers/file_read.hpp.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/status.hpp"
#include "core/trajectory/trajectory.hpp"
#include "drivers/file_read.hpp"

namespace splatmap {

/// Writes `bytes` to `path` atomically; creates missing parent folders.
Status write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

Result<Trajectory> read_tum_trajectory_file(const std::filesystem::path& path);
Status write_tum_trajectory_file(const std::filesystem::path& path, const Trajectory& trajectory);

}  // namespace splatmap
