#pragma once
// The text header of a binary little-endian PLY file (internal to ply_codec.cpp).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/common/status.hpp"

namespace splatmap {

struct PlyProperty {
  std::string name;
  std::string type;   ///< PLY scalar type name as written ("float", "uchar", ...), or "list"
  size_t offset = 0;  ///< byte offset within a row
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
  size_t row_bytes = 0;   ///< bytes per row (scalar properties only)
  bool has_list = false;  ///< rows have variable size
};

struct PlyHeader {
  std::string format;  ///< always "binary_little_endian" once parsed
  std::vector<PlyElement> elements;
  size_t data_offset = 0;  ///< first byte after the end_header line
};

/// Parses the header at the start of `bytes` (LF or CRLF lines; comment and obj_info skipped).
/// Only `format binary_little_endian 1.0` is accepted; ascii and big-endian are kParseError.
Result<PlyHeader> parse_ply_header(std::string_view bytes);

/// Byte offset of the first row of element `name` in a file of `total_bytes`, skipping the
/// fixed-size elements before it, and the element itself.
Result<std::pair<size_t, const PlyElement*>> locate_ply_element(const PlyHeader& header,
                                                                std::string_view name,
                                                                size_t total_bytes);

}  // namespace splatmap
