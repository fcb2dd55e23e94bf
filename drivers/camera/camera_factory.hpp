#pragma once
// Opens a live camera FrameSource from a source spec:
//   v4l2:COLOR[,DEPTH]   two V4L2 nodes (colour YUYV/RGB/MJPG, depth Z16), e.g. a RealSense D4xx
//   libcamera:[ID]       a libcamera colour camera paired with the V4L2 Z16 node
//   camera.depth_device openni2:[URI]        an OpenNI2 device or .oni recording
// Devices in the spec override config.color_device / config.depth_device.

#include <memory>
#include <string>

#include "core/common/status.hpp"
#include "drivers/camera/camera_config.hpp"
#include "drivers/frame_source.hpp"

namespace splatmap {

/// config.on_absent "exit": a device absent at start is a kDeviceGone error; "retry": the source
/// starts in the reconnecting state. A kind not built in is a kInvalidArgument error saying so.
Result<std::unique_ptr<FrameSource>> open_camera_source(const std::string& spec,
                                                        const CameraConfig& config);

}  // namespace splatmap
