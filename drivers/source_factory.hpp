#pragma once
// Opens a FrameSource from a source spec, the string users type on the command line and in config:
//   synthetic            the built-in procedural scene (the embedded default)
//   tum:PATH             a TUM RGB-D folder (also Bonn RGB-D, 7-Scenes / ICL-NUIM conversions)
//   replica:PATH         a Replica scene in the NICE-SLAM layout
//   v4l2:COLOR[,DEPTH]   live V4L2 colour + Z16 depth nodes (e.g. RealSense D4xx)
//   libcamera:[ID]       a libcamera colour camera paired with the V4L2 node camera.depth_device
//   openni2:[URI]        an OpenNI2 device or .oni recording
// Per-kind settings come from SourceConfig; the spec's PATH overrides the path field.

#include <memory>
#include <string>

#include "drivers/camera/camera_config.hpp"
#include "drivers/dataset/paced_source.hpp"
#include "drivers/dataset/replica_source.hpp"
#include "drivers/dataset/tum_source.hpp"
#include "drivers/frame_source.hpp"
#include "drivers/synthetic/synthetic_config.hpp"

namespace splatmap {

struct SourceConfig {
  std::string spec = "synthetic";  ///< which source: synthetic, tum:PATH, replica:PATH
  SyntheticConfig synthetic;       ///< used by "synthetic"
  TumConfig tum;                   ///< used by "tum:"
  ReplicaConfig replica;           ///< used by "replica:"
  CameraConfig camera;             ///< used by "v4l2:", "libcamera:", "openni2:"
  /// Replay pacing. Default: as fast as possible (offline processing and tests); the daemon sets
  /// real_time for live-like replays.
  PacingConfig pacing{.real_time = false, .speed = 1.0};
};

/// Opens the source named by config.spec; the error says what is wrong with the spec or the data.
Result<std::unique_ptr<FrameSource>> open_source(const SourceConfig& config);

}  // namespace splatmap
