#pragma once
// Whole-file reads and atomic writes (temp file in the same folder + fsync + rename), so a crash
// mid-write never leaves a truncated file under the final name.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/status.hpp"
#include "core/trajectory/trajectory.hpp"

namespace splatmap {

Result<std::string> read_text_file(const std::filesystem::path& path);
Result<std::vector<uint8_t>> read_binary_file(const std::filesystem::path& path);

/// Writes `bytes` to `path` atomically; creates missing parent folders.
Status write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

Result<Trajectory> read_tum_trajectory_file(const std::filesystem::path& path);
Status write_tum_trajectory_file(const std::filesystem::path& path, const Trajectory& trajectory);

}  // namespace splatmap
