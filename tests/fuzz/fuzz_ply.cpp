// libFuzzer harness: the 3DGS PLY decoder (header and body) on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/map/ply_codec.hpp"
#include "core/map/ply_header.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  (void)splatmap::parse_ply_header(bytes);
  if (auto map = splatmap::decode_ply(bytes)) (void)map->size();
  return 0;
}
