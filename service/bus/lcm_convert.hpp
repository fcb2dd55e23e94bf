#pragma once
// The LCM converter (the one file that includes the lcm-gen types): pipeline values <-> LCM
// messages (idl/lcm/*.lcm): poses, status, chunked maps and lossless RGB-D frames.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/common/status.hpp"
#include "core/frame/rgbd_frame.hpp"
#include "core/geometry/se3.hpp"
#include "service/bus/bus_messages.hpp"
#include "splatmap_lcm/map_chunk_t.hpp"
#include "splatmap_lcm/pose_t.hpp"
#include "splatmap_lcm/rgbd_frame_t.hpp"
#include "splatmap_lcm/status_t.hpp"

namespace splatmap::bus {

/// Microseconds of a time in seconds (LCM's `utime` convention), rounded.
int64_t to_utime(double t_s);
/// Seconds of a `utime`.
double from_utime(int64_t utime);

/// Pose message (bot_core.pose_t layout) of camera-to-map pose T_w_c at time t_s; velocities
/// and accelerations are zero (not estimated).
splatmap_lcm::pose_t to_lcm_pose(double t_s, const SE3& T_w_c);
/// Camera-to-map pose of a pose message.
SE3 from_lcm_pose(const splatmap_lcm::pose_t& msg);

/// Status message; t_s travels as utime (microseconds).
splatmap_lcm::status_t to_lcm_status(const StatusMessage& status);
/// Status of a message; kParseError when its state is not a TrackingState.
Result<StatusMessage> from_lcm_status(const splatmap_lcm::status_t& msg);

/// Lossless frame message (raw RGB8, raw float32 depth, mask, ground truth). The frame must pass
/// validate_frame (its error is returned otherwise).
Result<splatmap_lcm::rgbd_frame_t> to_lcm_frame(const RgbdFrame& frame);
/// Fills `frame` (reusing its buffers) from a message; bit-exact inverse of to_lcm_frame. Bad
/// sizes give kWrongSize, bad intrinsics or values kParseError; `frame` is then unspecified.
Status from_lcm_frame(const splatmap_lcm::rgbd_frame_t& msg, RgbdFrame& frame);
/// Decodes an encoded rgbd_frame_t of `size` bytes into `msg` (buffers reused). Its three array
/// lengths are checked against the bytes there are before the generated decoder sizes its
/// vectors, so a corrupt length never allocates more than the message holds (found by
/// fuzzing: the decoder resizes first, up to 2 GiB per array). kParseError when the bytes are
/// not one whole message.
Status decode_lcm_frame(const void* data, int size, splatmap_lcm::rgbd_frame_t& msg);
/// Decodes an encoded status_t for a client, checking its two string lengths first: lcm-gen's
/// decoder assigns `length - 1` bytes unchecked for a length <= 0 (INT32_MIN: a 2 GiB read past
/// the buffer; found by fuzz_lcm). kParseError when they do not fit or decoding fails.
Status decode_lcm_status(const void* data, int size, splatmap_lcm::status_t& msg);

/// Chunks of a map of `num_gaussians` at `chunk_gaussians` (>= 1) per chunk; an empty map is
/// one chunk.
int map_chunk_count(size_t num_gaussians, int chunk_gaussians);
/// Chunk `chunk_index` of a map (map.map non-null, index < map_chunk_count), with Gaussians
/// [chunk_index * chunk_gaussians, ...).
splatmap_lcm::map_chunk_t to_lcm_map_chunk(const MapMessage& map, int chunk_index,
                                           int chunk_gaussians);

/// Collects the chunks of one map version into a GaussianMap (statistics zero). Chunks may
/// arrive in any order; a chunk of another version than the one being collected drops the
/// partial map and starts collecting its own version (a newer map, or a restarted publisher).
class LcmMapAssembler {
 public:
  /// The whole map when this chunk completes its version, nullopt while chunks are missing.
  /// A chunk whose sizes disagree with its header or with its version's other chunks is an
  /// error (kParseError) and is dropped.
  Result<std::optional<MapMessage>> add(const splatmap_lcm::map_chunk_t& chunk);

 private:
  void start(const splatmap_lcm::map_chunk_t& chunk);

  int64_t version_ = 0;
  int64_t utime_ = 0;
  int32_t chunk_count_ = 0;  // 0 = collecting nothing
  int32_t total_ = 0;
  int sh_degree_ = 0;
  std::shared_ptr<GaussianMap> map_;
  std::vector<uint8_t> received_;  // [chunk_count_] 1 = chunk in
  int32_t chunks_in_ = 0;
  int64_t gaussians_in_ = 0;
};

}  // namespace splatmap::bus
