#include "drivers/dataset/tum_camera.hpp"

#include <yaml-cpp/yaml.h>

namespace splatmap {
namespace {

// Image size of the Freiburg Kinects, pixels.
constexpr int kTumWidth = 640;
constexpr int kTumHeight = 480;

PinholeCamera tum_camera(double fx, double fy, double cx, double cy,
                         std::array<double, 5> distortion) {
  PinholeCamera c;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  c.width = kTumWidth;
  c.height = kTumHeight;
  c.distortion = distortion;
  return c;
}

Result<CameraFile> parse_camera_node(const YAML::Node& root) {
  if (!root.IsMap()) return Error{ErrorCode::kParseError, "camera.yaml: expected a map of keys"};
  for (const char* key : {"width", "height", "fx", "fy", "cx", "cy"}) {
    if (!root[key]) {
      return Error{ErrorCode::kParseError, std::string("camera.yaml: missing ") + key};
    }
  }
  CameraFile file;
  PinholeCamera& c = file.camera;
  c.width = root["width"].as<int>();
  c.height = root["height"].as<int>();
  c.fx = root["fx"].as<double>();
  c.fy = root["fy"].as<double>();
  c.cx = root["cx"].as<double>();
  c.cy = root["cy"].as<double>();
  if (root["depth_factor"]) file.depth_factor = root["depth_factor"].as<double>();
  if (const YAML::Node d = root["distortion_k1_k2_p1_p2_k3"]) {
    if (!d.IsSequence() || d.size() != c.distortion.size()) {
      return Error{ErrorCode::kParseError,
                   "camera.yaml: distortion_k1_k2_p1_p2_k3 needs 5 numbers"};
    }
    for (size_t i = 0; i < c.distortion.size(); ++i) c.distortion[i] = d[i].as<double>();
  }
  if (Status s = c.validate()) return Error{ErrorCode::kParseError, "camera.yaml: " + s->detail};
  return file;
}

}  // namespace

Result<CameraFile> parse_camera_yaml(const std::string& text) {
  try {
    return parse_camera_node(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    return Error{ErrorCode::kParseError, std::string("camera.yaml: ") + e.what()};
  }
}

Result<PinholeCamera> tum_preset_camera(std::string_view name) {
  // TUM RGB-D benchmark, "file formats", intrinsic calibration of the colour cameras.
  if (name == "fr1") {
    return tum_camera(517.3, 516.5, 318.6, 255.3, {0.2624, -0.9531, -0.0054, 0.0026, 1.1633});
  }
  if (name == "fr2") {
    return tum_camera(520.9, 521.0, 325.1, 249.7, {0.2312, -0.7849, -0.0033, -0.0001, 0.9172});
  }
  if (name == "fr3") return tum_camera(535.4, 539.2, 320.1, 247.6, {});
  return Error{ErrorCode::kInvalidArgument,
               "intrinsics must be fr1, fr2 or fr3, got '" + std::string(name) + "'"};
}

}  // namespace splatmap
