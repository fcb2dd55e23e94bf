// CameraRgbdSource over scripted devices (no camera exists here): negotiation, conversion,
// pairing, typed skips, unplug/reconnect with backoff, interrupt; V4l2Device and the factory on
// nodes that do not exist.
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <atomic>
#include <deque>
#include <memory>
#include <thread>

#include "drivers/camera/camera_factory.hpp"
#include "drivers/camera/camera_rgbd_source.hpp"
#include "drivers/camera/v4l2_device.hpp"
#include "drivers/source_factory.hpp"

namespace splatmap::camera {
namespace {

constexpr int kW = 8;
constexpr int kH = 4;
constexpr int64_t kPeriodNs = 33'333'333;
constexpr int64_t kStartNs = 1'000'000'000;

struct Step {
  ReadOutcome outcome = ReadOutcome::kFrame;
  std::vector<uint8_t> bytes;
  int64_t t_ns = 0;
  int fail_opens = 0;  ///< on kGone: how many open() calls fail before the device reappears
};

struct Script {
  std::vector<StreamMode> modes;
  std::deque<Step> steps;
  int opens = 0;
  int fail_opens = 0;
};

class ScriptedDevice : public CameraDevice {
 public:
  ScriptedDevice(std::shared_ptr<Script> script, std::string name)
      : script_(std::move(script)), name_(std::move(name)) {}
  Status open() override {
    ++script_->opens;
    if (script_->fail_opens > 0) {
      --script_->fail_opens;
      return Error{ErrorCode::kDeviceGone, name_ + ": no such device"};
    }
    return std::nullopt;
  }
  std::vector<StreamMode> modes() const override { return script_->modes; }
  Status start(const StreamMode&) override { return std::nullopt; }
  ReadOutcome read(RawFrame& frame, int) override {
    if (script_->steps.empty()) return ReadOutcome::kTimeout;
    current_ = std::move(script_->steps.front());
    script_->steps.pop_front();
    if (current_.outcome == ReadOutcome::kGone) script_->fail_opens = current_.fail_opens;
    frame.bytes = current_.bytes;
    frame.t_ns = current_.t_ns;
    frame.stride = 0;
    return current_.outcome;
  }
  void close() override {}
  std::string name() const override { return name_; }

 private:
  std::shared_ptr<Script> script_;
  std::string name_;
  Step current_;
};

int64_t t_ns_of(int k) { return kStartNs + k * kPeriodNs; }
uint8_t luma_of(int k) { return static_cast<uint8_t>(40 + 20 * k); }
uint16_t z_of(int k) { return static_cast<uint16_t>(1000 + 100 * k); }

/// Grey YUYV frame k (U = V = 128).
Step yuyv_step(int k) {
  Step s;
  s.t_ns = t_ns_of(k);
  for (int i = 0; i < kW * kH / 2; ++i)
    s.bytes.insert(s.bytes.end(), {luma_of(k), 128, luma_of(k), 128});
  return s;
}

/// Constant Z16 frame k, little-endian.
Step z16_step(int k) {
  Step s;
  s.t_ns = t_ns_of(k);
  for (int i = 0; i < kW * kH; ++i) {
    s.bytes.push_back(static_cast<uint8_t>(z_of(k) & 0xff));
    s.bytes.push_back(static_cast<uint8_t>(z_of(k) >> 8));
  }
  return s;
}

Step gone_step(int fail_opens) { return {ReadOutcome::kGone, {}, 0, fail_opens}; }

CameraConfig small_config() {
  CameraConfig c;
  c.width = kW;
  c.height = kH;
  c.fps = 30.0;
  c.color_intrinsics = "500,510,3.5,1.5";
  c.reconnect_initial_s = 0.001;
  c.reconnect_max_s = 0.004;
  return c;
}

struct Rig {
  std::shared_ptr<Script> color = std::make_shared<Script>();
  std::shared_ptr<Script> depth = std::make_shared<Script>();

  Rig() {
    color->modes = {{V4L2_PIX_FMT_YUYV, kW, kH, 30.0}, {V4L2_PIX_FMT_MJPEG, 1280, 720, 30.0}};
    depth->modes = {{V4L2_PIX_FMT_Z16, kW, kH, 30.0}};
  }
  void add_frames(int from, int to) {
    for (int k = from; k < to; ++k) {
      color->steps.push_back(yuyv_step(k));
      depth->steps.push_back(z16_step(k));
    }
  }
  Result<std::unique_ptr<CameraRgbdSource>> open(const CameraConfig& config = small_config()) {
    return CameraRgbdSource::open(config, std::make_unique<ScriptedDevice>(color, "colour-node"),
                                  std::make_unique<ScriptedDevice>(depth, "depth-node"), "test");
  }
};

void expect_frame_k(const RgbdFrame& f, int k) {
  EXPECT_DOUBLE_EQ(f.t_s, static_cast<double>(t_ns_of(k)) * 1e-9);
  ASSERT_EQ(f.rgb.type(), CV_8UC3);
  ASSERT_EQ(f.rgb.size(), cv::Size(kW, kH));
  const double expected = 1.164 * (luma_of(k) - 16);  // BT.601 limited range, grey
  const cv::Vec3b px = f.rgb.at<cv::Vec3b>(2, 5);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], expected, 2.0) << "frame " << k;
  ASSERT_EQ(f.depth_m.type(), CV_32FC1);
  EXPECT_NEAR(f.depth_m.at<float>(3, 7), z_of(k) * 0.001, 1e-6);
}

ErrorCode skip_code(const ReadResult& r) {
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  return r.error ? r.error->code : ErrorCode::kCount;
}

TEST(CameraRgbdSource, DeliversPairedFramesWithPixelsDepthAndTimes) {
  Rig rig;
  rig.add_frames(0, 3);
  auto source = rig.open();
  ASSERT_TRUE(source) << source.error().to_string();
  EXPECT_EQ((*source)->device_state(), "streaming");
  RgbdFrame f;
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
    EXPECT_EQ(f.index, k);
    expect_frame_k(f, k);
    EXPECT_DOUBLE_EQ(f.camera.fx, 500.0);
    EXPECT_DOUBLE_EQ(f.camera.fy, 510.0);
    EXPECT_EQ(f.camera.width, kW);
    EXPECT_TRUE(validate_frame(f) == std::nullopt);
  }
  EXPECT_EQ((*source)->stats().frames_delivered, 3);
}

TEST(CameraRgbdSource, NegotiationFailureListsWhatTheDeviceOffers) {
  Rig rig;
  CameraConfig config = small_config();
  config.color_format = "rgb24";
  auto source = rig.open(config);
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(source.error().detail.find("colour-node"), std::string::npos);
  EXPECT_NE(source.error().detail.find("YUYV 8x4"), std::string::npos) << source.error().detail;
  EXPECT_NE(source.error().detail.find("MJPG 1280x720"), std::string::npos);
}

TEST(CameraRgbdSource, ShortReadIsSkippedAsWrongSize) {
  Rig rig;
  rig.add_frames(0, 3);
  rig.color->steps[1].bytes.resize(10);
  auto source = rig.open();
  ASSERT_TRUE(source);
  RgbdFrame f;
  ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 0);
  EXPECT_EQ(skip_code((*source)->next(f)), ErrorCode::kWrongSize);
  ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 2);
  EXPECT_EQ(f.index, 2);
  EXPECT_EQ((*source)->stats().skipped(ErrorCode::kWrongSize), 1);
}

TEST(CameraRgbdSource, ColourWithoutDepthPartnerIsSkippedAsMissingDepth) {
  Rig rig;
  rig.add_frames(0, 4);
  rig.depth->steps.erase(rig.depth->steps.begin() + 1);  // depth frame 1 never arrives
  auto source = rig.open();
  ASSERT_TRUE(source);
  RgbdFrame f;
  ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 0);
  EXPECT_EQ(skip_code((*source)->next(f)), ErrorCode::kMissingDepth);
  ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 2);
  EXPECT_EQ((*source)->stats().skipped(ErrorCode::kMissingDepth), 1);
}

TEST(CameraRgbdSource, BackwardsColourTimeIsSkipped) {
  Rig rig;
  rig.add_frames(0, 3);
  rig.color->steps[1].t_ns = t_ns_of(0) - 1000;
  auto source = rig.open();
  ASSERT_TRUE(source);
  RgbdFrame f;
  ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
  EXPECT_EQ(skip_code((*source)->next(f)), ErrorCode::kNonMonotonicTime);
}

TEST(CameraRgbdSource, UnplugReconnectsWithDoublingBackoffAndResumes) {
  Rig rig;
  rig.add_frames(0, 2);
  rig.color->steps.push_back(gone_step(3));  // vanishes; the next 3 opens fail
  rig.add_frames(2, 4);
  auto source = rig.open();
  ASSERT_TRUE(source);
  CameraRgbdSource& s = **source;
  RgbdFrame f;
  ASSERT_EQ(s.next(f).status, ReadStatus::kFrame);
  ASSERT_EQ(s.next(f).status, ReadStatus::kFrame);
  EXPECT_EQ(skip_code(s.next(f)), ErrorCode::kDeviceGone);
  EXPECT_EQ(s.device_state(), "reconnecting (attempt 1)");
  const double expected_waits[] = {0.001, 0.002, 0.004};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(skip_code(s.next(f)), ErrorCode::kDeviceGone);
    EXPECT_DOUBLE_EQ(s.last_wait_s(), expected_waits[i]);
    EXPECT_EQ(s.device_state(), "reconnecting (attempt " + std::to_string(i + 2) + ")");
  }
  ASSERT_EQ(s.next(f).status, ReadStatus::kFrame);
  EXPECT_DOUBLE_EQ(s.last_wait_s(), 0.004);  // capped at reconnect_max_s
  expect_frame_k(f, 2);
  EXPECT_EQ(s.device_state(), "streaming");
  EXPECT_EQ(s.stats().skipped(ErrorCode::kDeviceGone), 4);
  EXPECT_EQ(rig.color->opens, 5);
  ASSERT_EQ(s.next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 3);
}

TEST(CameraRgbdSource, InterruptDuringBackoffWaitReturnsEnd) {
  Rig rig;
  rig.color->steps.push_back(gone_step(0));
  CameraConfig config = small_config();
  config.reconnect_initial_s = 600.0;
  config.reconnect_max_s = 600.0;
  auto source = rig.open(config);
  ASSERT_TRUE(source);
  CameraRgbdSource& s = **source;
  RgbdFrame f;
  EXPECT_EQ(skip_code(s.next(f)), ErrorCode::kDeviceGone);
  std::atomic<int> status{-1};
  std::thread reader([&] { status = static_cast<int>(s.next(f).status); });
  // last_wait_s is set under the lock the wait releases: once it reads 600 the reader waits.
  while (s.last_wait_s() != 600.0) std::this_thread::yield();
  s.interrupt();
  reader.join();
  EXPECT_EQ(status.load(), static_cast<int>(ReadStatus::kEnd));
  EXPECT_EQ(s.device_state(), "stopped");
  EXPECT_EQ(s.next(f).status, ReadStatus::kEnd);
}

TEST(CameraRgbdSource, AbsentAtStartExitsOrRetriesAsConfigured) {
  Rig rig;
  rig.color->fail_opens = 1;
  auto exiting = rig.open();
  ASSERT_FALSE(exiting);
  EXPECT_EQ(exiting.error().code, ErrorCode::kDeviceGone);

  rig.color->fail_opens = 1;
  rig.add_frames(0, 1);
  CameraConfig config = small_config();
  config.on_absent = "retry";
  auto retrying = rig.open(config);
  ASSERT_TRUE(retrying);
  EXPECT_EQ((*retrying)->device_state(), "reconnecting (attempt 1)");
  RgbdFrame f;
  ASSERT_EQ((*retrying)->next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 0);
  EXPECT_EQ((*retrying)->device_state(), "streaming");
}

TEST(CameraRgbdSource, UnregisteredDepthIsRegisteredToColour) {
  Rig rig;
  rig.add_frames(0, 1);
  CameraConfig config = small_config();
  config.depth_registered = false;
  config.depth_intrinsics = config.color_intrinsics;  // same camera, identity extrinsics
  auto source = rig.open(config);
  ASSERT_TRUE(source) << source.error().to_string();
  RgbdFrame f;
  ASSERT_EQ((*source)->next(f).status, ReadStatus::kFrame);
  expect_frame_k(f, 0);

  config.depth_intrinsics = "";
  auto missing = rig.open(config);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().detail.find("camera.depth_intrinsics"), std::string::npos);
}

TEST(V4l2Device, MissingNodeIsDeviceGoneNamingThePath) {
  V4l2Device device("/dev/splatmap-no-such-video9");
  Status err = device.open();
  ASSERT_TRUE(err);
  EXPECT_EQ(err->code, ErrorCode::kDeviceGone);
  EXPECT_NE(err->detail.find("/dev/splatmap-no-such-video9"), std::string::npos);
  EXPECT_NE(err->detail.find("video nodes present"), std::string::npos) << err->detail;
}

TEST(CameraFactory, V4l2SpecOverridesDevicesAndHonoursOnAbsent) {
  CameraConfig config;
  auto exiting = open_camera_source("v4l2:/nonexistent/video70,/nonexistent/video71", config);
  ASSERT_FALSE(exiting);
  EXPECT_EQ(exiting.error().code, ErrorCode::kDeviceGone);
  EXPECT_NE(exiting.error().detail.find("/nonexistent/video70"), std::string::npos);

  config.on_absent = "retry";
  auto retrying = open_camera_source("v4l2:/nonexistent/video70,/nonexistent/video71", config);
  ASSERT_TRUE(retrying) << retrying.error().to_string();
  EXPECT_EQ((*retrying)->device_state(), "reconnecting (attempt 1)");
  EXPECT_EQ((*retrying)->info().name, "v4l2:/nonexistent/video70,/nonexistent/video71");

#ifdef SPLATMAP_HAVE_LIBCAMERA
  CameraConfig no_depth;
  no_depth.depth_device = "";  // libcamera gives colour only
  auto libcamera = open_camera_source("libcamera:", no_depth);
  ASSERT_FALSE(libcamera);
  EXPECT_NE(libcamera.error().detail.find("depth_device"), std::string::npos);
#else
  auto libcamera = open_camera_source("libcamera:", CameraConfig{});
  ASSERT_FALSE(libcamera);
  EXPECT_NE(libcamera.error().detail.find("not built"), std::string::npos);
#endif
  EXPECT_EQ(libcamera.error().code, ErrorCode::kInvalidArgument);

  SourceConfig source_config;  // open_source routes camera specs here
  source_config.spec = "v4l2:/nonexistent/video70,/nonexistent/video71";
  auto routed = open_source(source_config);
  ASSERT_FALSE(routed);
  EXPECT_EQ(routed.error().code, ErrorCode::kDeviceGone);

  auto unknown = open_camera_source("webcam:0", config);
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace splatmap::camera
