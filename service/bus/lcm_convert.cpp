#include "service/bus/lcm_convert.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <string>

namespace splatmap::bus {
namespace {

// rgbd_frame_t.depth is little-endian float32, copied as raw bytes.
static_assert(std::endian::native == std::endian::little, "LCM depth bytes assume little-endian");

/// Largest |norm - 1| of a recorded ground-truth quaternion (SE3 keeps them unit to ~1e-16).
constexpr double kUnitQuatTolerance = 1e-9;

using splatmap_lcm::rgbd_frame_t;
using splatmap_lcm::status_t;

/// Row-major bytes of an image (any continuity).
void pack_rows(const cv::Mat& image, std::vector<uint8_t>& out) {
  const size_t row_bytes = image.cols * image.elemSize();
  out.resize(row_bytes * image.rows);
  for (int y = 0; y < image.rows; ++y) {
    std::memcpy(out.data() + y * row_bytes, image.ptr(y), row_bytes);
  }
}

void unpack_rows(const std::vector<uint8_t>& bytes, int rows, int cols, int type, cv::Mat& out) {
  out.create(rows, cols, type);
  const size_t row_bytes = cols * out.elemSize();
  for (int y = 0; y < rows; ++y) std::memcpy(out.ptr(y), bytes.data() + y * row_bytes, row_bytes);
}

Error size_error(const char* field, int64_t got, int64_t expected) {
  return Error{ErrorCode::kWrongSize, "rgbd_frame_t." + std::string(field) + " is " +
                                          std::to_string(got) + " bytes, expected " +
                                          std::to_string(expected)};
}

}  // namespace

int64_t to_utime(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

double from_utime(int64_t utime) { return static_cast<double>(utime) * 1e-6; }

splatmap_lcm::pose_t to_lcm_pose(double t_s, const SE3& T_w_c) {
  splatmap_lcm::pose_t msg{};
  msg.utime = to_utime(t_s);
  const Eigen::Vector3d& t = T_w_c.translation();
  const Eigen::Quaterniond& q = T_w_c.rotation();
  for (int i = 0; i < 3; ++i) {
    msg.pos[i] = t[i];
    msg.vel[i] = 0.0;
    msg.rotation_rate[i] = 0.0;
    msg.accel[i] = 0.0;
  }
  msg.orientation[0] = q.w();
  msg.orientation[1] = q.x();
  msg.orientation[2] = q.y();
  msg.orientation[3] = q.z();
  return msg;
}

SE3 from_lcm_pose(const splatmap_lcm::pose_t& msg) {
  const Eigen::Quaterniond q(msg.orientation[0], msg.orientation[1], msg.orientation[2],
                             msg.orientation[3]);
  return SE3(q.normalized(), Eigen::Vector3d(msg.pos[0], msg.pos[1], msg.pos[2]));
}

splatmap_lcm::status_t to_lcm_status(const StatusMessage& s) {
  splatmap_lcm::status_t m{};
  m.utime = to_utime(s.t_s);
  m.uptime_s = s.uptime_s;
  m.frame_index = s.frame_index;
  m.state = static_cast<int8_t>(s.state);
  m.inlier_ratio = s.quality.inlier_ratio;
  m.coverage = s.quality.coverage;
  m.rms_geo_m = s.quality.rms_geo_m;
  m.rms_photo = s.quality.rms_photo;
  m.coarse_iterations = s.quality.coarse_iterations;
  m.fine_iterations = s.quality.fine_iterations;
  m.fine_loss_initial = s.quality.fine_loss_initial;
  m.fine_loss_final = s.quality.fine_loss_final;
  m.fps = s.fps;
  m.map_size = s.map_size;
  m.map_version = s.map_version;
  m.rss_mib = s.rss_mib;
  m.map_cap = s.map_cap;
  m.compactions = s.compactions;
  m.throttled = s.throttled;
  m.map_bytes_copies = s.map_memory.map_copies;
  m.map_bytes_optimizer = s.map_memory.optimizer;
  m.map_bytes_rasterizers = s.map_memory.rasterizers;
  m.map_bytes_keyframes = s.map_memory.keyframes;
  m.masked_fraction = s.masking.masked_fraction;
  m.mask_iou = s.masking.mask_iou;
  m.prior_failures = s.masking.prior_failures;
  m.masks_received = s.masking.masks_received;
  m.masks_rejected = s.masking.masks_rejected;
  m.breaker_trips = s.masking.breaker_trips;
  m.frames_read = s.frames_read;
  m.frames_skipped = s.frames_skipped;
  m.frames_dropped = s.frames_dropped;
  m.keyframes = s.keyframes;
  m.keyframes_dropped = s.keyframes_dropped;
  m.lost_frames = s.lost_frames;
  m.publish_dropped = s.publish_dropped;
  m.errors = s.errors;
  m.source = s.source;
  m.source_state = s.source_state;
  return m;
}

Result<StatusMessage> from_lcm_status(const splatmap_lcm::status_t& m) {
  if (m.state < 0 || m.state > static_cast<int8_t>(TrackingState::kNewSegment)) {
    return Error{ErrorCode::kParseError,
                 "status_t.state " + std::to_string(m.state) + " is not a tracking state"};
  }
  StatusMessage s;
  s.t_s = from_utime(m.utime);
  s.uptime_s = m.uptime_s;
  s.frame_index = m.frame_index;
  s.state = static_cast<TrackingState>(m.state);
  s.quality = {m.inlier_ratio,    m.rms_geo_m,         m.rms_photo,       m.coarse_iterations,
               m.fine_iterations, m.fine_loss_initial, m.fine_loss_final, m.coverage};
  s.fps = m.fps;
  s.map_size = m.map_size;
  s.map_version = m.map_version;
  s.rss_mib = m.rss_mib;
  s.map_cap = m.map_cap;
  s.compactions = m.compactions;
  s.throttled = m.throttled;
  s.map_memory = {m.map_bytes_copies, m.map_bytes_optimizer, m.map_bytes_rasterizers,
                  m.map_bytes_keyframes};
  s.masking.masked_fraction = m.masked_fraction;
  s.masking.mask_iou = m.mask_iou;
  s.masking.prior_failures = m.prior_failures;
  s.masking.masks_received = m.masks_received;
  s.masking.masks_rejected = m.masks_rejected;
  s.masking.breaker_trips = m.breaker_trips;
  s.frames_read = m.frames_read;
  s.frames_skipped = m.frames_skipped;
  s.frames_dropped = m.frames_dropped;
  s.keyframes = m.keyframes;
  s.keyframes_dropped = m.keyframes_dropped;
  s.lost_frames = m.lost_frames;
  s.publish_dropped = m.publish_dropped;
  s.errors = m.errors;
  s.source = m.source;
  s.source_state = m.source_state;
  return s;
}

Result<rgbd_frame_t> to_lcm_frame(const RgbdFrame& f) {
  if (auto err = validate_frame(f)) return *err;
  const int64_t pixels = int64_t{f.width()} * f.height();
  if (pixels * 4 > std::numeric_limits<int32_t>::max()) {
    return Error{ErrorCode::kWrongSize, "frame too large for rgbd_frame_t"};
  }
  rgbd_frame_t m{};
  m.utime = to_utime(f.t_s);
  m.t_s = f.t_s;
  m.index = f.index;
  m.width = f.width();
  m.height = f.height();
  m.fx = f.camera.fx, m.fy = f.camera.fy, m.cx = f.camera.cx, m.cy = f.camera.cy;
  std::copy(f.camera.distortion.begin(), f.camera.distortion.end(), m.distortion);
  pack_rows(f.rgb, m.rgb);
  pack_rows(f.depth_m, m.depth);
  if (!f.mask.empty()) pack_rows(f.mask, m.mask);
  if (!f.no_data.empty()) pack_rows(f.no_data, m.no_data);
  m.rgb_size = static_cast<int32_t>(m.rgb.size());
  m.depth_size = static_cast<int32_t>(m.depth.size());
  m.mask_size = static_cast<int32_t>(m.mask.size());
  m.no_data_size = static_cast<int32_t>(m.no_data.size());
  m.has_ground_truth = f.T_w_c_gt.has_value();
  const SE3 gt = f.T_w_c_gt.value_or(SE3());
  const Eigen::Quaterniond& q = gt.rotation();
  for (int i = 0; i < 3; ++i) m.gt_position[i] = gt.translation()[i];
  m.gt_orientation[0] = q.w(), m.gt_orientation[1] = q.x();
  m.gt_orientation[2] = q.y(), m.gt_orientation[3] = q.z();
  return m;
}

namespace {

/// Offset of rgb_size in an encoded rgbd_frame_t: the 8-byte type hash, then utime, t_s, index
/// (8 each), width, height (4 each), fx, fy, cx, cy (8 each), distortion (5 x 8). A test
/// (LcmConvert.FrameLengthsAreCheckedBeforeDecoding) keeps it equal to lcm-gen's layout.
constexpr int64_t kRgbSizeOffset = 8 + 3 * 8 + 2 * 4 + 4 * 8 + 5 * 8;

/// The big-endian int32 at `at`, or -1 when it lies beyond `size`.
int64_t int32_at(const uint8_t* p, int64_t size, int64_t at) {
  if (at < 0 || at + 4 > size) return -1;
  return static_cast<int32_t>((uint32_t{p[at]} << 24) | (uint32_t{p[at + 1]} << 16) |
                              (uint32_t{p[at + 2]} << 8) | uint32_t{p[at + 3]});
}

/// Checks the consecutive variable-length fields that start at byte `at` (each an int32 length
/// >= min_length, then that many bytes) against `size`, then runs lcm-gen's decoder, which sizes
/// them unchecked, and requires it to use every byte.
template <class Msg>
Status decode_checked(const char* type, const void* data, int size, int64_t at,
                      std::initializer_list<const char*> lengths, int64_t min_length, Msg& msg) {
  auto bad = [type](const std::string& why) {
    return Error{ErrorCode::kParseError, std::string("not a valid ") + type + ": " + why};
  };
  const auto* p = static_cast<const uint8_t*>(data);
  // The type hash first, so a message of another version of the type (e.g. a log recorded
  // before a field was added) is named as such rather than as a size mismatch.
  uint64_t hash = 0;
  for (int i = 0; i < 8 && i < size; ++i) hash = (hash << 8) | p[i];
  if (size < 8 || hash != static_cast<uint64_t>(Msg::getHash())) {
    return bad(
        "its type hash is not this build's (another version of the type: a log recorded "
        "by an older splatmap needs recording again)");
  }
  for (const char* name : lengths) {
    const int64_t n = int32_at(p, size, at);
    if (n < min_length || n > size - at - 4) {
      return bad(std::string(name) + " " + std::to_string(n) + " does not fit its " +
                 std::to_string(size) + " bytes");
    }
    at += 4 + n;
  }
  int used = -1;
  try {
    used = msg.decode(data, 0, size);
  } catch (const std::exception& e) {  // the generated decoder's allocations
    return bad(e.what());
  }
  if (used != size)
    return bad("decoded " + std::to_string(used) + " of " + std::to_string(size) + " bytes");
  return std::nullopt;
}

}  // namespace

Status decode_lcm_frame(const void* data, int size, rgbd_frame_t& msg) {
  return decode_checked("rgbd_frame_t", data, size, kRgbSizeOffset,
                        {"rgb_size", "depth_size", "mask_size", "no_data_size"}, 0, msg);
}

Status decode_lcm_status(const void* data, int size, status_t& msg) {
  // The strings are the last two fields; before them everything has a fixed size (an empty
  // string encodes as its length 1 and the NUL, and a string's length counts its NUL).
  static const int64_t kSourceLenOffset = status_t{}.getEncodedSize() - 2 * (4 + 1);
  return decode_checked("status_t", data, size, kSourceLenOffset,
                        {"source length", "source_state length"}, 1, msg);
}

Status from_lcm_frame(const rgbd_frame_t& m, RgbdFrame& f) {
  if (m.width <= 0 || m.height <= 0) {
    return Error{ErrorCode::kWrongSize,
                 "rgbd_frame_t size " + std::to_string(m.width) + "x" + std::to_string(m.height)};
  }
  const int64_t pixels = int64_t{m.width} * m.height;
  if (m.rgb_size != 3 * pixels) return size_error("rgb", m.rgb_size, 3 * pixels);
  if (m.depth_size != 4 * pixels) return size_error("depth", m.depth_size, 4 * pixels);
  if (m.mask_size != 0 && m.mask_size != pixels) return size_error("mask", m.mask_size, pixels);
  if (m.no_data_size != 0 && m.no_data_size != pixels) {
    return size_error("no_data", m.no_data_size, pixels);
  }
  PinholeCamera camera;
  camera.fx = m.fx, camera.fy = m.fy, camera.cx = m.cx, camera.cy = m.cy;
  camera.width = m.width, camera.height = m.height;
  std::copy(m.distortion, m.distortion + 5, camera.distortion.begin());
  if (auto err = camera.validate()) return Error{ErrorCode::kParseError, err->detail};
  if (!std::isfinite(m.t_s)) return Error{ErrorCode::kParseError, "rgbd_frame_t.t_s not finite"};
  f.index = m.index;
  f.t_s = m.t_s;
  f.camera = camera;
  unpack_rows(m.rgb, m.height, m.width, CV_8UC3, f.rgb);
  unpack_rows(m.depth, m.height, m.width, CV_32FC1, f.depth_m);
  if (m.mask_size > 0) {
    unpack_rows(m.mask, m.height, m.width, CV_8UC1, f.mask);
  } else {
    f.mask.release();
  }
  if (m.no_data_size > 0) {
    unpack_rows(m.no_data, m.height, m.width, CV_8UC1, f.no_data);
  } else {
    f.no_data.release();
  }
  f.T_w_c_gt.reset();
  if (m.has_ground_truth) {
    const double* q = m.gt_orientation;
    const Eigen::Quaterniond rotation(q[0], q[1], q[2], q[3]);
    if (!(std::abs(rotation.norm() - 1.0) <= kUnitQuatTolerance)) {
      return Error{ErrorCode::kParseError, "rgbd_frame_t.gt_orientation is not a unit quaternion"};
    }
    // As recorded, not renormalised: the replayed pose is the source's, bit for bit.
    f.T_w_c_gt = SE3::from_unit_quaternion(
        rotation, Eigen::Vector3d(m.gt_position[0], m.gt_position[1], m.gt_position[2]));
  }
  return std::nullopt;
}

}  // namespace splatmap::bus
