#include "drivers/camera/camera_config.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

namespace splatmap {
namespace {

constexpr double kUnitQuaternionTolerance = 1e-3;  // |‖q‖ - 1| accepted (hand-typed values)

Error bad(const std::string& field, const std::string& bound, double got) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", got);
  return Error{ErrorCode::kInvalidArgument,
               "camera." + field + " must be " + bound + ", got " + buf};
}

Error bad_text(const std::string& field, const std::string& bound, const std::string& got) {
  return Error{ErrorCode::kInvalidArgument,
               "camera." + field + " must be " + bound + ", got \"" + got + "\""};
}

bool positive(double x) { return std::isfinite(x) && x > 0.0; }

/// Comma-separated finite numbers, each optionally surrounded by spaces; nullopt when malformed.
std::optional<std::vector<double>> parse_numbers(const std::string& text) {
  std::vector<double> values;
  size_t begin = 0;
  while (true) {
    size_t end = text.find(',', begin);
    if (end == std::string::npos) end = text.size();
    const size_t first = text.find_first_not_of(' ', begin);
    size_t last = end;
    while (last > begin && text[last - 1] == ' ') --last;
    if (first >= last) return std::nullopt;
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(text.data() + first, text.data() + last, value);
    if (ec != std::errc() || ptr != text.data() + last || !std::isfinite(value)) {
      return std::nullopt;
    }
    values.push_back(value);
    if (end == text.size()) return values;
    begin = end + 1;
  }
}

bool one_of(const std::string& value, std::initializer_list<const char*> allowed) {
  for (const char* a : allowed) {
    if (value == a) return true;
  }
  return false;
}

}  // namespace

Result<std::optional<PinholeCamera>> parse_intrinsics(const std::string& text, int width,
                                                      int height, const char* field) {
  if (text.empty()) return std::optional<PinholeCamera>();
  const std::optional<std::vector<double>> v = parse_numbers(text);
  if (!v || v->size() != 4) {
    return Error{
        ErrorCode::kInvalidArgument,
        std::string(field) + " must be \"fx,fy,cx,cy\" (4 finite numbers), got \"" + text + "\""};
  }
  PinholeCamera camera;
  camera.fx = (*v)[0];
  camera.fy = (*v)[1];
  camera.cx = (*v)[2];
  camera.cy = (*v)[3];
  camera.width = width;
  camera.height = height;
  if (Status s = camera.validate()) {
    return Error{ErrorCode::kInvalidArgument, std::string(field) + ": " + s->detail};
  }
  return std::optional<PinholeCamera>(camera);
}

Result<SE3> parse_extrinsics(const std::string& text, const char* field) {
  const std::optional<std::vector<double>> v = parse_numbers(text);
  if (!v || v->size() != 7) {
    return Error{ErrorCode::kInvalidArgument,
                 std::string(field) +
                     " must be \"tx,ty,tz,qx,qy,qz,qw\" (7 finite numbers), got \"" + text + "\""};
  }
  const std::vector<double>& x = *v;
  const Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
  if (std::abs(q.norm() - 1.0) > kUnitQuaternionTolerance) {
    return Error{ErrorCode::kInvalidArgument, std::string(field) +
                                                  " quaternion must have unit norm (within 1e-3), "
                                                  "got norm " +
                                                  std::to_string(q.norm())};
  }
  return SE3(q, Eigen::Vector3d(x[0], x[1], x[2]));
}

Status CameraConfig::validate() const {
  if (width < 1) return bad("width", ">= 1", width);
  if (height < 1) return bad("height", ">= 1", height);
  if (!positive(fps)) return bad("fps", "finite and > 0", fps);
  if (!one_of(color_format, {"auto", "rgb24", "yuyv", "mjpg", "bgr24"})) {
    return bad_text("color_format", "one of auto, rgb24, yuyv, mjpg, bgr24", color_format);
  }
  if (color_device.empty()) return bad_text("color_device", "a device path", color_device);
  if (depth_device.empty()) return bad_text("depth_device", "a device path", depth_device);
  if (depth_width < 0) return bad("depth_width", ">= 0 (0 = the colour width)", depth_width);
  if (depth_height < 0) return bad("depth_height", ">= 0 (0 = the colour height)", depth_height);
  if (!positive(depth_unit_m)) return bad("depth_unit_m", "finite and > 0", depth_unit_m);
  if (!positive(pair_tolerance_s)) {
    return bad("pair_tolerance_s", "finite and > 0", pair_tolerance_s);
  }
  auto intrinsics = parse_intrinsics(color_intrinsics, width, height, "camera.color_intrinsics");
  if (!intrinsics) return intrinsics.error();
  intrinsics =
      parse_intrinsics(depth_intrinsics, depth_width == 0 ? width : depth_width,
                       depth_height == 0 ? height : depth_height, "camera.depth_intrinsics");
  if (!intrinsics) return intrinsics.error();
  if (Result<SE3> T_c_d = parse_extrinsics(depth_to_color, "camera.depth_to_color"); !T_c_d) {
    return T_c_d.error();
  }
  if (read_timeout_ms < 1) return bad("read_timeout_ms", ">= 1", read_timeout_ms);
  if (!positive(reconnect_initial_s)) {
    return bad("reconnect_initial_s", "finite and > 0", reconnect_initial_s);
  }
  if (!(std::isfinite(reconnect_max_s) && reconnect_max_s >= reconnect_initial_s)) {
    return bad("reconnect_max_s", "finite and >= reconnect_initial_s", reconnect_max_s);
  }
  if (!one_of(on_absent, {"exit", "retry"})) {
    return bad_text("on_absent", "exit or retry", on_absent);
  }
  if (!(std::isfinite(playback_speed) && playback_speed >= 0.0)) {
    return bad("playback_speed", "finite and >= 0", playback_speed);
  }
  return std::nullopt;
}

}  // namespace splatmap
