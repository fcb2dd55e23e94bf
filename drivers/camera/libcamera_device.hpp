#pragma once
// CameraDevice over libcamera 0.0.3 (colour only: libcamera has no depth API). The libcamera
// headers stay in the .cpp so the rest of the project builds without them; the function exists
// when the build defines SPLATMAP_HAVE_LIBCAMERA.

#include <memory>
#include <string>

#include "drivers/camera/camera_device.hpp"

namespace splatmap::camera {

/// A device for the libcamera camera `camera_id` ("" = the first camera found). Nothing is
/// touched until open(); open() fails with kDeviceGone naming the cameras found ("no cameras").
/// Modes are the VideoRecording role's formats as V4L2 fourccs (RGB24, BGR24, YUYV, MJPG).
std::unique_ptr<CameraDevice> make_libcamera_device(const std::string& camera_id);

}  // namespace splatmap::camera
