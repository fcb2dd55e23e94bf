#pragma once
// Settings of the live camera sources (source specs "v4l2:COLOR[,DEPTH]", "libcamera:[ID]",
// "openni2:[URI or FILE.oni]"); the spec's device fields override the config's.

#include <optional>
#include <string>

#include "core/common/status.hpp"
#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"

namespace splatmap {

struct CameraConfig {
  int width = 640;                    ///< colour width, px
  int height = 480;                   ///< colour height, px
  double fps = 30.0;                  ///< frame rate asked for, Hz
  std::string color_format = "auto";  ///< auto (rgb24, yuyv, mjpg, bgr24 in that order), or one
  std::string color_device = "/dev/video4";  ///< V4L2 colour node (v4l2:COLOR overrides)
  std::string depth_device = "/dev/video2";  ///< V4L2 Z16 depth node (v4l2:COLOR,DEPTH overrides)
  int depth_width = 0;                       ///< depth width, px (0 = the colour width)
  int depth_height = 0;                      ///< depth height, px (0 = the colour height)
  double depth_unit_m = 0.001;               ///< metres per Z16 unit (RealSense D4xx: 0.001)
  double pair_tolerance_s = 0.015;    ///< largest colour/depth timestamp difference of a pair, s
  bool depth_registered = true;       ///< depth already in the colour camera's frame (aligned)
  std::string color_intrinsics = "";  ///< "fx,fy,cx,cy" of the colour camera ("" = driver default)
  std::string depth_intrinsics = "";  ///< "fx,fy,cx,cy" of the depth camera (unregistered only)
  /// depth camera to colour camera "tx,ty,tz,qx,qy,qz,qw" (metres; unregistered only)
  std::string depth_to_color = "0,0,0,0,0,0,1";
  int read_timeout_ms = 1000;        ///< a stream silent this long counts as stalled, ms
  double reconnect_initial_s = 0.5;  ///< first wait before reopening a vanished device, s
  double reconnect_max_s = 8.0;      ///< the wait doubles up to this, s
  std::string on_absent = "exit";    ///< device missing at start: exit (error) or retry
  double playback_speed = 1.0;  ///< openni2 .oni files: 1 = real time, 2 = twice; 0 = no waiting

  /// Errors name the field ("camera.fps must be > 0, got 0").
  Status validate() const;
};

/// Parses "fx,fy,cx,cy" (pixels) into an undistorted camera of `width` x `height`; "" gives
/// nullopt (take the intrinsics from the device). `field` is the dotted name the error names,
/// e.g. "camera.color_intrinsics" (kInvalidArgument).
Result<std::optional<PinholeCamera>> parse_intrinsics(const std::string& text, int width,
                                                      int height, const char* field);

/// Parses "tx,ty,tz,qx,qy,qz,qw" (metres; quaternion within 1e-3 of unit norm, renormalised).
/// `field` is the dotted name the error names, e.g. "camera.depth_to_color" (kInvalidArgument).
Result<SE3> parse_extrinsics(const std::string& text, const char* field);

}  // namespace splatmap
