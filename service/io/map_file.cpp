#include "service/io/map_file.hpp"

#include <string_view>

#include "core/map/ply_codec.hpp"
#include "service/io/file_io.hpp"

namespace splatmap {

Status write_ply_file(const std::filesystem::path& path, const GaussianMap& map) {
  if (auto err = map.validate()) {
    return Error{err->code, path.string() + ": not written: " + err->detail};
  }
  return write_file_atomic(path, encode_ply(map));
}

Result<GaussianMap> read_ply_file(const std::filesystem::path& path) {
  auto bytes = read_file_text(path);
  if (!bytes) return bytes.error();
  auto map = decode_ply(*bytes);
  if (!map) return Error{map.error().code, path.string() + ": " + map.error().detail};
  return map;
}

}  // namespace splatmap
