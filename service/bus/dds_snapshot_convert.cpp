// The chunked map snapshot (splatmap::msg::MapSnapshotChunk): one chunk of a map, and the
// reader's side that puts the chunks of a version back together. Declared in dds_convert.hpp.

#include <algorithm>
#include <cstring>

#include "service/bus/dds_convert.hpp"

namespace splatmap::bus {
namespace {

// A sequence viewing values [first * stride, (first + n) * stride) of `values`.
dds_sequence_float view(std::span<const float> values, size_t first, size_t n, size_t stride) {
  dds_sequence_float seq{};
  seq._length = static_cast<uint32_t>(n * stride);
  seq._maximum = seq._length;
  seq._buffer = n == 0 ? nullptr : const_cast<float*>(values.data() + first * stride);
  seq._release = false;
  return seq;
}

// Copies a received sequence of n * stride values to Gaussians [first, first + n) of `out`.
void copy_into(const dds_sequence_float& seq, std::span<float> out, size_t first, size_t stride) {
  if (seq._length == 0) return;
  std::memcpy(out.data() + first * stride, seq._buffer, seq._length * sizeof(float));
}

Error chunk_error(const splatmap_msg_MapSnapshotChunk& chunk, const std::string& what) {
  return Error{ErrorCode::kParseError, "map snapshot version " + std::to_string(chunk.version) +
                                           " chunk " + std::to_string(chunk.chunk_index) + ": " +
                                           what};
}

// Checks the chunk on its own: index in range, array lengths agree with n and sh_degree.
Status check_chunk(const splatmap_msg_MapSnapshotChunk& c) {
  if (c.sh_degree > kMaxShDegree) return chunk_error(c, "sh_degree above 3");
  if (c.chunk_index >= c.chunk_count) return chunk_error(c, "chunk_index >= chunk_count");
  if (c.total_gaussians > kMaxMapGaussians) return chunk_error(c, "total_gaussians too large");
  const size_t n = c.opacity_logits._length;
  const size_t rest = static_cast<size_t>(sh_rest_count(c.sh_degree));
  if (c.means._length != 3 * n || c.log_scales._length != 3 * n || c.quats._length != 4 * n ||
      c.sh_dc._length != 3 * n || c.sh_rest._length != rest * n) {
    return chunk_error(c, "array lengths disagree with " + std::to_string(n) + " Gaussians");
  }
  if (size_t{c.first_gaussian} + n > c.total_gaussians) {
    return chunk_error(c, "Gaussians beyond total_gaussians");
  }
  return std::nullopt;
}

}  // namespace

uint32_t snapshot_chunk_count(size_t n, uint32_t chunk_gaussians) {
  SPLATMAP_CHECK(chunk_gaussians >= 1, "snapshot_chunk_count: chunk_gaussians must be >= 1");
  if (n == 0) return 1;
  return static_cast<uint32_t>((n + chunk_gaussians - 1) / chunk_gaussians);
}

splatmap_msg_MapSnapshotChunk to_snapshot_chunk(const MapMessage& map, const std::string& frame_id,
                                                uint32_t chunk_gaussians, uint32_t chunk_index) {
  SPLATMAP_CHECK(map.map != nullptr, "to_snapshot_chunk: null map");
  const GaussianMap& m = *map.map;
  const uint32_t count = snapshot_chunk_count(m.size(), chunk_gaussians);
  SPLATMAP_CHECK(chunk_index < count, "to_snapshot_chunk: chunk_index out of range");
  const size_t first = size_t{chunk_index} * chunk_gaussians;
  const size_t n = std::min<size_t>(chunk_gaussians, m.size() - std::min(first, m.size()));

  splatmap_msg_MapSnapshotChunk chunk{};
  chunk.chunk_index = chunk_index;
  chunk.version = map.version;
  chunk.stamp = to_ros_time(map.t_s);
  chunk.frame_id = const_cast<char*>(frame_id.c_str());
  chunk.chunk_count = count;
  chunk.total_gaussians = static_cast<uint32_t>(m.size());
  chunk.first_gaussian = static_cast<uint32_t>(first);
  chunk.sh_degree = static_cast<uint8_t>(m.sh_degree());
  chunk.means = view(m.means(), first, n, 3);
  chunk.log_scales = view(m.log_scales(), first, n, 3);
  chunk.quats = view(m.quats(), first, n, 4);
  chunk.opacity_logits = view(m.opacity_logits(), first, n, 1);
  chunk.sh_dc = view(m.sh_dc(), first, n, 3);
  chunk.sh_rest = view(m.sh_rest(), first, n, m.sh_rest_stride());
  return chunk;
}

Result<std::optional<AssembledMap>> MapAssembler::add(const splatmap_msg_MapSnapshotChunk& c) {
  if (Status bad = check_chunk(c)) return *bad;
  auto [it, inserted] = partials_.try_emplace(c.version);
  Partial& p = it->second;
  if (inserted) {
    p.chunk_count = c.chunk_count;
    p.received.assign(c.chunk_count, 0);
    p.result.version = c.version;
    p.result.t_s = from_ros_time(c.stamp);
    p.result.frame_id = c.frame_id != nullptr ? c.frame_id : "";
    p.result.map = GaussianMap(c.sh_degree);
    p.result.map.resize(c.total_gaussians);
  } else if (c.chunk_count != p.chunk_count || c.total_gaussians != p.result.map.size() ||
             c.sh_degree != p.result.map.sh_degree()) {
    return chunk_error(c, "chunk_count, total_gaussians or sh_degree differ from its version");
  }
  if (p.received[c.chunk_index] != 0) return std::optional<AssembledMap>{};  // a repeat

  GaussianMap& m = p.result.map;
  const size_t first = c.first_gaussian;
  copy_into(c.means, m.means(), first, 3);
  copy_into(c.log_scales, m.log_scales(), first, 3);
  copy_into(c.quats, m.quats(), first, 4);
  copy_into(c.opacity_logits, m.opacity_logits(), first, 1);
  copy_into(c.sh_dc, m.sh_dc(), first, 3);
  copy_into(c.sh_rest, m.sh_rest(), first, m.sh_rest_stride());
  p.received[c.chunk_index] = 1;
  ++p.chunks_received;
  p.gaussians_received += c.opacity_logits._length;
  if (p.chunks_received < p.chunk_count) return std::optional<AssembledMap>{};

  const bool covered = p.gaussians_received == m.size();
  AssembledMap done = std::move(p.result);
  partials_.erase(partials_.begin(), std::next(it));  // this version and older partial ones
  if (!covered) return chunk_error(c, "the chunks of the version do not cover its Gaussians");
  return std::optional<AssembledMap>(std::move(done));
}

}  // namespace splatmap::bus
