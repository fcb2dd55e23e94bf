#include "core/map/ply_codec.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "core/map/ply_header.hpp"

namespace splatmap {
namespace {

constexpr size_t kFloatBytes = 4;
/// Relative deviation of |q| from 1 up to which a decoded quaternion already counts as unit
/// (a few float32 ulps), so files written from normalised maps round-trip bit-exactly.
constexpr double kUnitQuatTolerance = 1e-6;

/// Our per-Gaussian properties (normals excluded) in file order.
std::vector<std::string> gaussian_property_names(int sh_degree) {
  std::vector<std::string> names = {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int k = 0; k < sh_rest_count(sh_degree); ++k) {
    names.push_back("f_rest_" + std::to_string(k));
  }
  for (const char* n :
       {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    names.emplace_back(n);
  }
  return names;
}

// Byte order is fixed by the shifts, so these are little-endian whatever std::endian::native is.
// Writes v at dst and returns the byte after it.
char* put_f32_le(float v, char* dst) {
  const auto u = std::bit_cast<uint32_t>(v);
  for (size_t b = 0; b < kFloatBytes; ++b) *dst++ = static_cast<char>((u >> (8 * b)) & 0xffu);
  return dst;
}

float get_f32_le(const char* p) {
  uint32_t u = 0;
  for (size_t b = 0; b < kFloatBytes; ++b) u |= uint32_t{static_cast<uint8_t>(p[b])} << (8 * b);
  return std::bit_cast<float>(u);
}

Error parse_error(const std::string& detail) {
  return Error{ErrorCode::kParseError, "PLY: " + detail};
}

/// SH degree whose f_rest count is `count`, if any.
std::optional<int> degree_from_rest_count(size_t count) {
  for (int d = 0; d <= kMaxShDegree; ++d) {
    if (static_cast<size_t>(sh_rest_count(d)) == count) return d;
  }
  return std::nullopt;
}

bool is_f_rest(std::string_view name) {
  constexpr std::string_view kPrefix = "f_rest_";
  if (name.size() <= kPrefix.size() || name.substr(0, kPrefix.size()) != kPrefix) return false;
  for (char c : name.substr(kPrefix.size())) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

/// Where one float comes from (byte offset in a row) and goes to (map array, stride).
struct Slot {
  const std::string* name;
  size_t src_offset;
  float* dst;
  size_t dst_stride;
};

/// Row offsets of our properties in gaussian_property_names() order, checking presence and type.
Result<std::vector<size_t>> find_offsets(const PlyElement& v,
                                         const std::vector<std::string>& names) {
  std::vector<size_t> offsets;
  for (const std::string& name : names) {
    const PlyProperty* found = nullptr;
    for (const PlyProperty& p : v.props) {
      if (p.name != name) continue;
      if (found != nullptr) return parse_error("duplicate property '" + name + "'");
      found = &p;
    }
    if (found == nullptr) return parse_error("missing property '" + name + "'");
    if (found->type != "float" && found->type != "float32") {
      return parse_error("property '" + name + "' is " + found->type + ", need float");
    }
    offsets.push_back(found->offset);
  }
  return offsets;
}

std::vector<Slot> make_slots(GaussianMap& map, const std::vector<std::string>& names,
                             const std::vector<size_t>& offsets) {
  std::vector<Slot> slots;
  auto add = [&](std::span<float> array, size_t stride) {
    for (size_t k = 0; k < stride; ++k) {
      const size_t s = slots.size();
      // An empty map's arrays have no data: nullptr + k would be undefined (UBSan found it).
      float* first = array.empty() ? nullptr : array.data() + k;
      slots.push_back({&names[s], offsets[s], first, stride});
    }
  };
  add(map.means(), 3);
  add(map.sh_dc(), 3);
  add(map.sh_rest(), map.sh_rest_stride());
  add(map.opacity_logits(), 1);
  add(map.log_scales(), 3);
  add(map.quats(), 4);
  return slots;
}

/// Scales the quaternion of vertex i to unit length unless it already is.
Status normalise_quat(float* q, size_t i) {
  const double norm = std::sqrt(double{q[0]} * q[0] + double{q[1]} * q[1] + double{q[2]} * q[2] +
                                double{q[3]} * q[3]);
  if (norm == 0.0) return parse_error("vertex " + std::to_string(i) + ": rot_0..rot_3 is zero");
  if (std::abs(norm - 1.0) <= kUnitQuatTolerance) return std::nullopt;
  for (int k = 0; k < 4; ++k) q[k] = static_cast<float>(q[k] / norm);
  return std::nullopt;
}

}  // namespace

std::string encode_ply(const GaussianMap& map) {
  const size_t n = map.size();
  std::string out = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n);
  std::vector<std::string> names = gaussian_property_names(map.sh_degree());
  names.insert(names.begin() + 3, {"nx", "ny", "nz"});
  for (const std::string& name : names) out += "\nproperty float " + name;
  out += "\nend_header\n";
  const size_t header_bytes = out.size();
  out.resize(header_bytes + n * names.size() * kFloatBytes);
  char* dst = out.data() + header_bytes;
  auto put = [&dst](std::span<const float> array, size_t stride, size_t i) {
    for (size_t k = 0; k < stride; ++k) dst = put_f32_le(array[i * stride + k], dst);
  };
  for (size_t i = 0; i < n; ++i) {
    put(map.means(), 3, i);
    for (int k = 0; k < 3; ++k) dst = put_f32_le(0.0f, dst);  // nx ny nz
    put(map.sh_dc(), 3, i);
    put(map.sh_rest(), map.sh_rest_stride(), i);
    put(map.opacity_logits(), 1, i);
    put(map.log_scales(), 3, i);
    put(map.quats(), 4, i);
  }
  return out;
}

Result<GaussianMap> decode_ply(std::string_view bytes) {
  auto header = parse_ply_header(bytes);
  if (!header) return header.error();
  auto located = locate_ply_element(*header, "vertex", bytes.size());
  if (!located) return located.error();
  const auto [offset, vertex] = *located;
  if (vertex->has_list) return parse_error("list property in vertex element not supported");
  if (vertex->count > static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
    return parse_error("too many vertices: " + std::to_string(vertex->count));
  }
  const size_t n = static_cast<size_t>(vertex->count);
  const size_t row = vertex->row_bytes;
  size_t rest_count = 0;
  for (const PlyProperty& p : vertex->props) rest_count += is_f_rest(p.name) ? 1 : 0;
  const std::optional<int> degree = degree_from_rest_count(rest_count);
  if (!degree) {
    return parse_error(std::to_string(rest_count) + " f_rest properties (need 0, 9, 24 or 45)");
  }
  const std::vector<std::string> names = gaussian_property_names(*degree);
  auto offsets = find_offsets(*vertex, names);
  if (!offsets) return offsets.error();
  if (n > (bytes.size() - offset) / row) {
    return parse_error("truncated: " + std::to_string(n) + " vertices of " + std::to_string(row) +
                       " bytes need " + std::to_string(n * row) + " bytes, only " +
                       std::to_string(bytes.size() - offset) + " follow the header");
  }

  GaussianMap map(*degree);
  map.resize(n);
  const std::vector<Slot> slots = make_slots(map, names, *offsets);
  for (size_t i = 0; i < n; ++i) {
    const char* src = bytes.data() + offset + i * row;
    for (const Slot& s : slots) {
      const float v = get_f32_le(src + s.src_offset);
      if (!std::isfinite(v)) {
        return parse_error("vertex " + std::to_string(i) + ": property '" + *s.name + "' is " +
                           (std::isnan(v) ? "NaN" : "infinite"));
      }
      s.dst[i * s.dst_stride] = v;
    }
    if (auto err = normalise_quat(&map.quats()[4 * i], i)) return *err;
  }
  return map;
}

}  // namespace splatmap
