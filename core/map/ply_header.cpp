#include "core/map/ply_header.hpp"

#include <charconv>
#include <optional>

namespace splatmap {
namespace {

Error parse_error(const std::string& detail) {
  return Error{ErrorCode::kParseError, "PLY: " + detail};
}

/// Size in bytes of a PLY scalar type name, or 0 if unknown.
size_t scalar_size(std::string_view type) {
  if (type == "char" || type == "int8" || type == "uchar" || type == "uint8") return 1;
  if (type == "short" || type == "int16" || type == "ushort" || type == "uint16") return 2;
  if (type == "int" || type == "int32" || type == "uint" || type == "uint32") return 4;
  if (type == "float" || type == "float32") return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

/// Applies one header line (already split, not ply/end_header) to `h`.
Status apply_header_line(const std::vector<std::string_view>& w, PlyHeader& h) {
  if (w[0] == "comment" || w[0] == "obj_info") return std::nullopt;
  if (w[0] == "format" && w.size() == 3) {
    if (w[1] == "ascii" || w[1] == "binary_big_endian") {
      return parse_error("format " + std::string(w[1]) +
                         " not supported (only binary_little_endian)");
    }
    if (w[1] != "binary_little_endian" || w[2] != "1.0") return parse_error("unknown format line");
    h.format = w[1];
    return std::nullopt;
  }
  if (w[0] == "element" && w.size() == 3) {
    PlyElement e{std::string(w[1]), 0, {}, 0, false};
    const auto [end, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
    if (ec != std::errc() || end != w[2].data() + w[2].size()) {
      return parse_error("bad element count '" + std::string(w[2]) + "'");
    }
    h.elements.push_back(std::move(e));
    return std::nullopt;
  }
  if (w[0] == "property" && !h.elements.empty()) {
    PlyElement& e = h.elements.back();
    if (w.size() == 5 && w[1] == "list") {
      e.has_list = true;
      e.props.push_back({std::string(w[4]), "list", 0});
      return std::nullopt;
    }
    const size_t size = w.size() == 3 ? scalar_size(w[1]) : 0;
    if (size == 0) return parse_error("bad property line in element " + e.name);
    e.props.push_back({std::string(w[2]), std::string(w[1]), e.row_bytes});
    e.row_bytes += size;
    return std::nullopt;
  }
  return parse_error("unexpected header line starting with '" + std::string(w[0]) + "'");
}

}  // namespace

Result<PlyHeader> parse_ply_header(std::string_view bytes) {
  PlyHeader h;
  size_t pos = 0;
  for (size_t line_no = 0;; ++line_no) {
    const size_t nl = bytes.find('\n', pos);
    if (nl == std::string_view::npos) return parse_error("header has no end_header line");
    std::string_view line = bytes.substr(pos, nl - pos);
    pos = nl + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 0) {
      if (line != "ply") return parse_error("not a PLY file (first line is not 'ply')");
      continue;
    }
    const auto words = split_words(line);
    if (words.empty()) continue;
    if (words.size() == 1 && words[0] == "end_header") break;
    if (auto err = apply_header_line(words, h)) return *err;
  }
  if (h.format.empty()) return parse_error("header has no format line");
  h.data_offset = pos;
  return h;
}

Result<std::pair<size_t, const PlyElement*>> locate_ply_element(const PlyHeader& h,
                                                                std::string_view name,
                                                                size_t total) {
  size_t offset = h.data_offset;
  for (const PlyElement& e : h.elements) {
    if (e.name == name) return std::pair{offset, &e};
    if (e.has_list) {
      return parse_error("list element '" + e.name + "' before " + std::string(name));
    }
    const size_t left = total - offset;
    if (e.row_bytes != 0 && e.count > left / e.row_bytes) {
      return parse_error("truncated in element '" + e.name + "'");
    }
    offset += static_cast<size_t>(e.count) * e.row_bytes;
  }
  return parse_error("no element '" + std::string(name) + "'");
}

}  // namespace splatmap
