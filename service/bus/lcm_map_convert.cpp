// The LCM converter's map part (declared in lcm_convert.hpp): a GaussianMap split into
// map_chunk_t messages and collected back.

#include <algorithm>
#include <limits>
#include <span>
#include <string>

#include "service/bus/lcm_convert.hpp"

namespace splatmap::bus {
namespace {

using splatmap_lcm::map_chunk_t;

/// Appends `count` Gaussians' values (stride floats each) of `src` from Gaussian `first`.
void copy_span(std::span<const float> src, size_t first, size_t count, size_t stride, int32_t& n,
               std::vector<float>& dst) {
  dst.assign(src.begin() + first * stride, src.begin() + (first + count) * stride);
  n = static_cast<int32_t>(dst.size());
}

void paste_span(const std::vector<float>& src, size_t first, size_t stride, std::span<float> dst) {
  std::copy(src.begin(), src.end(), dst.begin() + first * stride);
}

Error chunk_error(const map_chunk_t& c, const std::string& what) {
  return Error{ErrorCode::kParseError, "map_chunk_t version " + std::to_string(c.version) +
                                           " chunk " + std::to_string(c.chunk_index) + ": " + what};
}

/// Checks one chunk against its own header.
Status check_chunk(const map_chunk_t& c) {
  if (c.sh_degree < 0 || c.sh_degree > kMaxShDegree) return chunk_error(c, "bad sh_degree");
  if (c.chunk_count < 1 || c.chunk_index < 0 || c.chunk_index >= c.chunk_count) {
    return chunk_error(c, "chunk_index outside chunk_count");
  }
  if (c.total_gaussians > static_cast<int64_t>(kMaxMapGaussians)) {
    return chunk_error(c, "total_gaussians too large");
  }
  if (c.count < 0 || c.first_gaussian < 0 || c.total_gaussians < 0 ||
      int64_t{c.first_gaussian} + c.count > c.total_gaussians) {
    return chunk_error(c, "Gaussians outside total_gaussians");
  }
  const int64_t n = c.count;
  if (c.n_means != 3 * n || c.n_log_scales != 3 * n || c.n_quats != 4 * n ||
      c.n_opacity_logits != n || c.n_sh_dc != 3 * n ||
      c.n_sh_rest != sh_rest_count(c.sh_degree) * n) {
    return chunk_error(c, "array lengths disagree with count");
  }
  return std::nullopt;
}

}  // namespace

int map_chunk_count(size_t num_gaussians, int chunk_gaussians) {
  SPLATMAP_CHECK(chunk_gaussians >= 1, "map chunks need >= 1 Gaussian each");
  const size_t per = static_cast<size_t>(chunk_gaussians);
  return std::max(1, static_cast<int>((num_gaussians + per - 1) / per));
}

map_chunk_t to_lcm_map_chunk(const MapMessage& msg, int chunk_index, int chunk_gaussians) {
  SPLATMAP_CHECK(msg.map != nullptr, "to_lcm_map_chunk: null map");
  const GaussianMap& map = *msg.map;
  SPLATMAP_CHECK(map.size() <= static_cast<size_t>(std::numeric_limits<int32_t>::max()),
                 "map too large for map_chunk_t");
  const int chunks = map_chunk_count(map.size(), chunk_gaussians);
  SPLATMAP_CHECK(chunk_index >= 0 && chunk_index < chunks, "map chunk index out of range");
  const size_t first = static_cast<size_t>(chunk_index) * chunk_gaussians;
  const size_t count =
      std::min(map.size() - std::min(first, map.size()), static_cast<size_t>(chunk_gaussians));
  map_chunk_t c{};
  c.utime = to_utime(msg.t_s);
  c.version = msg.version;
  c.chunk_index = chunk_index;
  c.chunk_count = chunks;
  c.total_gaussians = static_cast<int32_t>(map.size());
  c.first_gaussian = static_cast<int32_t>(first);
  c.sh_degree = static_cast<int8_t>(map.sh_degree());
  c.count = static_cast<int32_t>(count);
  copy_span(map.means(), first, count, 3, c.n_means, c.means);
  copy_span(map.log_scales(), first, count, 3, c.n_log_scales, c.log_scales);
  copy_span(map.quats(), first, count, 4, c.n_quats, c.quats);
  copy_span(map.opacity_logits(), first, count, 1, c.n_opacity_logits, c.opacity_logits);
  copy_span(map.sh_dc(), first, count, 3, c.n_sh_dc, c.sh_dc);
  copy_span(map.sh_rest(), first, count, map.sh_rest_stride(), c.n_sh_rest, c.sh_rest);
  return c;
}

void LcmMapAssembler::start(const map_chunk_t& c) {
  version_ = c.version;
  utime_ = c.utime;
  chunk_count_ = c.chunk_count;
  total_ = c.total_gaussians;
  sh_degree_ = c.sh_degree;
  map_ = std::make_shared<GaussianMap>(sh_degree_);
  map_->resize(static_cast<size_t>(total_));
  received_.assign(static_cast<size_t>(chunk_count_), 0);
  chunks_in_ = 0;
  gaussians_in_ = 0;
}

Result<std::optional<MapMessage>> LcmMapAssembler::add(const map_chunk_t& c) {
  if (auto err = check_chunk(c)) return *err;
  if (chunk_count_ == 0 || c.version != version_) start(c);
  if (c.chunk_count != chunk_count_ || c.total_gaussians != total_ || c.sh_degree != sh_degree_ ||
      c.utime != utime_) {
    return chunk_error(c, "header disagrees with the version's other chunks");
  }
  if (received_[c.chunk_index]) return std::optional<MapMessage>();  // duplicate
  const size_t first = static_cast<size_t>(c.first_gaussian);
  paste_span(c.means, first, 3, map_->means());
  paste_span(c.log_scales, first, 3, map_->log_scales());
  paste_span(c.quats, first, 4, map_->quats());
  paste_span(c.opacity_logits, first, 1, map_->opacity_logits());
  paste_span(c.sh_dc, first, 3, map_->sh_dc());
  paste_span(c.sh_rest, first, map_->sh_rest_stride(), map_->sh_rest());
  received_[c.chunk_index] = 1;
  ++chunks_in_;
  gaussians_in_ += c.count;
  if (chunks_in_ < chunk_count_) return std::optional<MapMessage>();
  chunk_count_ = 0;  // done: the next chunk starts a new collection
  if (gaussians_in_ != total_) return chunk_error(c, "chunks do not add up to total_gaussians");
  MapMessage out;
  out.version = version_;
  out.t_s = from_utime(utime_);
  out.map = std::move(map_);
  return std::optional<MapMessage>(std::move(out));
}

}  // namespace splatmap::bus
