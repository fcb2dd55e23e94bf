#pragma once
// Intrinsics of TUM-layout folders: the flat camera.yaml kept next to the data, and TUM's
// published calibrations of the three Freiburg Kinects.

#include <optional>
#include <string>
#include <string_view>

#include "core/common/status.hpp"
#include "core/geometry/camera.hpp"

namespace splatmap {

struct CameraFile {
  PinholeCamera camera;
  std::optional<double> depth_factor;  ///< depth PNG units per metre, when the file gives one
};

/// Parses camera.yaml: required keys width height fx fy cx cy; optional depth_factor and
/// distortion_k1_k2_p1_p2_k3 (a list of 5). The error names the key.
Result<CameraFile> parse_camera_yaml(const std::string& text);

/// TUM's published intrinsics (640x480) for "fr1", "fr2" or "fr3" (fr3 images are undistorted
/// already); kInvalidArgument for any other name.
Result<PinholeCamera> tum_preset_camera(std::string_view name);

}  // namespace splatmap
