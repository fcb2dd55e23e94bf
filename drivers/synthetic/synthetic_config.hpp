#pragma once
// Configuration of the synthetic RGB-D source: a procedural textured room rendered by ray casting
// along a hand-held-like ground-truth trajectory, with an optional walking person and optional
// Kinect-like sensor noise. Defaults are the embedded demo scene.

#include <cstdint>

#include "core/common/status.hpp"
#include "core/geometry/camera.hpp"

namespace splatmap {

struct SyntheticConfig {
  PinholeCamera camera;   ///< size and intrinsics of rendered frames (no distortion)
  int num_frames = 300;   ///< frames delivered before kEnd
  int first_frame = 0;    ///< index of the first frame delivered (e.g. to continue a stopped run)
  double rate_hz = 30.0;  ///< frame rate, Hz; frame i has t_s = i / rate_hz
  uint64_t seed = 1;      ///< seed of textures, colours and noise (same seed = same bytes)
  int num_threads = 2;    ///< threads used to render one frame (parallel_for)
  bool moving_object = false;  ///< add a person-sized box walking across the room; mask = 255 on it
  bool person_approach = false;  ///< with moving_object: the person walks up to the camera
                                 ///< instead and fills most of the view (t 1-9 s)

  bool depth_noise = false;         ///< Kinect-like sensor model: axial noise, holes, colour noise
  bool quantize_disparity = false;  ///< with depth_noise: round depth to disparity steps
  double disparity_baseline_m = 0.075;  ///< projector-camera baseline for quantisation, metres
  double disparity_step_px = 0.125;     ///< disparity quantum, pixels (Kinect v1: 1/8)
  double max_range_m = 8.0;      ///< with depth_noise: depth beyond this is invalid (0), metres
  double edge_jump_rel = 0.04;   ///< with depth_noise: hole where a 4-neighbour's depth differs by
                                 ///< more than this fraction of the depth (discontinuity)
  double grazing_cos_min = 0.2;  ///< with depth_noise: hole where |cos(ray, normal)| < this
  int dropout_blobs = 25;        ///< with depth_noise: random round holes per frame
  double dropout_radius_px = 4.0;  ///< with depth_noise: largest dropout radius, pixels (>= 1)
  double color_noise_sigma = 1.5;  ///< with depth_noise: colour noise std-dev, 8-bit levels

  /// Checks every field; the error names it, e.g. "synthetic.num_frames must be >= 1, got 0".
  Status validate() const;
};

}  // namespace splatmap
