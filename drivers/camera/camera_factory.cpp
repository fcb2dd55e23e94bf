#include "drivers/camera/camera_factory.hpp"

#include <utility>

#include "drivers/camera/camera_rgbd_source.hpp"
#include "drivers/camera/v4l2_device.hpp"
#ifdef SPLATMAP_HAVE_LIBCAMERA
#include "drivers/camera/libcamera_device.hpp"
#endif
#ifdef SPLATMAP_HAVE_OPENNI2
#include "drivers/camera/openni2_source.hpp"
#endif

namespace splatmap {
namespace {

Result<std::unique_ptr<FrameSource>> open_pair(const CameraConfig& config,
                                               std::unique_ptr<camera::CameraDevice> color,
                                               std::unique_ptr<camera::CameraDevice> depth,
                                               const std::string& name) {
  auto source = camera::CameraRgbdSource::open(config, std::move(color), std::move(depth), name);
  if (!source) return source.error();
  return std::unique_ptr<FrameSource>(std::move(source).value());
}

Result<std::unique_ptr<FrameSource>> open_v4l2(const std::string& arg, CameraConfig config) {
  const size_t comma = arg.find(',');
  const std::string color = arg.substr(0, comma);
  const std::string depth = comma == std::string::npos ? "" : arg.substr(comma + 1);
  if (!color.empty()) config.color_device = color;
  if (!depth.empty()) config.depth_device = depth;
  if (config.color_device.empty() || config.depth_device.empty()) {
    return Error{ErrorCode::kInvalidArgument,
                 "v4l2 needs a colour and a depth node: v4l2:COLOR,DEPTH or camera.color_device "
                 "and camera.depth_device"};
  }
  return open_pair(config, std::make_unique<camera::V4l2Device>(config.color_device),
                   std::make_unique<camera::V4l2Device>(config.depth_device),
                   "v4l2:" + config.color_device + "," + config.depth_device);
}

Result<std::unique_ptr<FrameSource>> open_libcamera(const std::string& id,
                                                    const CameraConfig& config) {
#ifdef SPLATMAP_HAVE_LIBCAMERA
  if (config.depth_device.empty()) {
    return Error{ErrorCode::kInvalidArgument,
                 "libcamera gives colour only: set camera.depth_device to a Z16 node"};
  }
  return open_pair(config, camera::make_libcamera_device(id),
                   std::make_unique<camera::V4l2Device>(config.depth_device),
                   "libcamera:" + id + "," + config.depth_device);
#else
  (void)id;
  (void)config;
  return Error{ErrorCode::kInvalidArgument,
               "libcamera support is not built (libcamera-dev was not found at configure time)"};
#endif
}

Result<std::unique_ptr<FrameSource>> open_openni2(const std::string& uri,
                                                  const CameraConfig& config) {
#ifdef SPLATMAP_HAVE_OPENNI2
  return open_openni2_source(uri, config);
#else
  (void)uri;
  (void)config;
  return Error{ErrorCode::kInvalidArgument,
               "openni2 support is not built (libopenni2-dev was not found at configure time)"};
#endif
}

}  // namespace

Result<std::unique_ptr<FrameSource>> open_camera_source(const std::string& spec,
                                                        const CameraConfig& config) {
  if (auto err = config.validate()) return *err;
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string arg = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "v4l2") return open_v4l2(arg, config);
  if (kind == "libcamera") return open_libcamera(arg, config);
  if (kind == "openni2") return open_openni2(arg, config);
  return Error{ErrorCode::kInvalidArgument,
               "unknown camera source '" + spec +
                   "' (expected v4l2:COLOR[,DEPTH], libcamera:[ID] or openni2:[URI])"};
}

}  // namespace splatmap
