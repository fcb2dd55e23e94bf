#pragma once
// Whole-file reads for sources and tools, telling apart a missing file (kMissingFile) from one that
// exists but cannot be read, e.g. a directory or no permission (kUnreadable).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/common/status.hpp"

namespace splatmap {

/// Reads all bytes of `path` into `bytes`, reusing its capacity.
Status read_file_bytes(const std::filesystem::path& path, std::vector<uint8_t>& bytes);

/// Reads a text file (index files, camera.yaml, traj.txt).
Result<std::string> read_file_text(const std::filesystem::path& path);

}  // namespace splatmap
