#include "drivers/camera/camera_device.hpp"

#include <cmath>
#include <cstdio>
#include <optional>

namespace splatmap::camera {
namespace {

constexpr double kFpsSlackHz = 0.05;  // 29.97 Hz counts as meeting a 30 Hz request

std::string fps_text(double fps) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", fps);
  return buf;
}

std::string mode_text(const StreamMode& m) {
  return fourcc_text(m.fourcc) + " " + std::to_string(m.width) + "x" + std::to_string(m.height) +
         "@" + fps_text(m.fps);
}

std::string request_text(const StreamRequest& r) {
  std::string formats;
  for (uint32_t f : r.fourccs) formats += (formats.empty() ? "" : "/") + fourcc_text(f);
  if (formats.empty()) formats = "any format";
  const std::string size = r.width == 0 && r.height == 0
                               ? "any size"
                               : (r.width == 0 ? "any" : std::to_string(r.width)) + "x" +
                                     (r.height == 0 ? "any" : std::to_string(r.height));
  return formats + " " + size + " @" + (r.fps > 0.0 ? fps_text(r.fps) : "any");
}

/// Among the modes of `fourcc` with the requested size (the first offered size when 0), the
/// nearest rate at or above the request, else the highest (any rate: the highest).
std::optional<StreamMode> best_of_format(const std::vector<StreamMode>& offered, uint32_t fourcc,
                                         const StreamRequest& r) {
  std::optional<StreamMode> size;
  for (const StreamMode& m : offered) {
    if (m.fourcc == fourcc && (r.width == 0 || m.width == r.width) &&
        (r.height == 0 || m.height == r.height)) {
      size = m;
      break;
    }
  }
  if (!size) return std::nullopt;
  std::optional<StreamMode> at_or_above;
  StreamMode highest = *size;
  for (const StreamMode& m : offered) {
    if (m.fourcc != fourcc || m.width != size->width || m.height != size->height) continue;
    if (m.fps > highest.fps) highest = m;
    if (r.fps > 0.0 && m.fps >= r.fps - kFpsSlackHz && (!at_or_above || m.fps < at_or_above->fps)) {
      at_or_above = m;
    }
  }
  return at_or_above ? *at_or_above : highest;
}

}  // namespace

Result<StreamMode> choose_mode(const std::vector<StreamMode>& offered, const StreamRequest& request,
                               const std::string& device_name) {
  std::vector<uint32_t> formats = request.fourccs;
  if (formats.empty()) {
    for (const StreamMode& m : offered) formats.push_back(m.fourcc);
  }
  for (uint32_t fourcc : formats) {
    if (std::optional<StreamMode> m = best_of_format(offered, fourcc, request)) return *m;
  }
  std::string list;
  for (const StreamMode& m : offered) list += (list.empty() ? "" : ", ") + mode_text(m);
  if (list.empty()) list = "no modes";
  return Error{ErrorCode::kInvalidArgument, device_name + " offers no mode matching " +
                                                request_text(request) + "; it offers: " + list};
}

std::string fourcc_text(uint32_t fourcc) {
  std::string text(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<char>((fourcc >> (8 * i)) & 0xffu);
    text[i] = (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  return text;
}

}  // namespace splatmap::camera
