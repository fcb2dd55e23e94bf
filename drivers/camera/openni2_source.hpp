#pragma once
// RGB-D frames from an OpenNI2 device (PrimeSense, Kinect, Xtion, Orbbec) or an .oni recording
// played as a device. The OpenNI2 headers stay in the .cpp; the function exists when the build
// defines SPLATMAP_HAVE_OPENNI2.

#include <memory>
#include <string>

#include "core/common/status.hpp"
#include "drivers/camera/camera_config.hpp"
#include "drivers/frame_source.hpp"

namespace splatmap {

/// Opens `uri` ("" = any device; a path ending in .oni plays the recording in real time, once)
/// with depth and colour streams in the modes closest to config.width/height/fps, depth
/// registered to colour and frame sync on where the device supports them. Intrinsics come from
/// the colour stream's field of view. Errors: kDeviceGone with OpenNI's own message when the
/// device or file cannot be opened; kInvalidArgument when it lacks a depth or colour stream in a
/// usable format, or depth and colour sizes differ.
/// The source's next(): kSkipped(kDeviceGone) after the device was unplugged (device_state
/// "gone"), kSkipped(kIoError) after config.read_timeout_ms without frames ("stalled"), kEnd at
/// the end of a recording or after interrupt().
Result<std::unique_ptr<FrameSource>> open_openni2_source(const std::string& uri,
                                                         const CameraConfig& config);

}  // namespace splatmap
