// Camera config validation, intrinsics/extrinsics strings, and mode negotiation.

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "drivers/camera/camera_config.hpp"
#include "drivers/camera/camera_device.hpp"

namespace splatmap {
namespace {

constexpr uint32_t fourcc(char a, char b, char c, char d) {
  return static_cast<uint32_t>(a) | (static_cast<uint32_t>(b) << 8) |
         (static_cast<uint32_t>(c) << 16) | (static_cast<uint32_t>(d) << 24);
}
constexpr uint32_t kYuyv = fourcc('Y', 'U', 'Y', 'V');
constexpr uint32_t kMjpg = fourcc('M', 'J', 'P', 'G');
constexpr uint32_t kZ16 = fourcc('Z', '1', '6', ' ');

TEST(CameraConfig, DefaultsValidate) { EXPECT_FALSE(CameraConfig{}.validate().has_value()); }

TEST(CameraConfig, EveryFieldIsChecked) {
  struct Case {
    std::function<void(CameraConfig&)> mutate;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](CameraConfig& c) { c.width = 0; }, "camera.width must be >= 1, got 0"},
      {[](CameraConfig& c) { c.height = -1; }, "camera.height must be >= 1, got -1"},
      {[](CameraConfig& c) { c.fps = 0; }, "camera.fps must be finite and > 0, got 0"},
      {[](CameraConfig& c) { c.color_format = "nv12"; }, "camera.color_format must be one of"},
      {[](CameraConfig& c) { c.color_device = ""; }, "camera.color_device must be"},
      {[](CameraConfig& c) { c.depth_device = ""; }, "camera.depth_device must be"},
      {[](CameraConfig& c) { c.depth_width = -2; }, "camera.depth_width must be >= 0"},
      {[](CameraConfig& c) { c.depth_height = -2; }, "camera.depth_height must be >= 0"},
      {[](CameraConfig& c) { c.depth_unit_m = 0; }, "camera.depth_unit_m must be finite and > 0"},
      {[](CameraConfig& c) { c.pair_tolerance_s = -0.1; }, "camera.pair_tolerance_s must be"},
      {[](CameraConfig& c) { c.color_intrinsics = "1,2"; }, "camera.color_intrinsics must be"},
      {[](CameraConfig& c) { c.depth_intrinsics = "0,1,2,3"; }, "camera.depth_intrinsics: "},
      {[](CameraConfig& c) { c.depth_to_color = "0,0,0"; }, "camera.depth_to_color must be"},
      {[](CameraConfig& c) { c.read_timeout_ms = 0; }, "camera.read_timeout_ms must be >= 1"},
      {[](CameraConfig& c) { c.reconnect_initial_s = 0; }, "camera.reconnect_initial_s must be"},
      {[](CameraConfig& c) { c.reconnect_max_s = 0.1; }, "camera.reconnect_max_s must be"},
      {[](CameraConfig& c) { c.on_absent = "wait"; }, "camera.on_absent must be exit or retry"},
      {[](CameraConfig& c) { c.playback_speed = -1.0; }, "camera.playback_speed must be"},
  };
  for (const Case& c : cases) {
    CameraConfig config;
    c.mutate(config);
    const Status s = config.validate();
    ASSERT_TRUE(s.has_value()) << c.message;
    EXPECT_EQ(s->code, ErrorCode::kInvalidArgument);
    EXPECT_EQ(s->detail.rfind(c.message, 0), 0u) << s->detail;
  }
}

TEST(CameraConfig, ParsesIntrinsics) {
  auto none = parse_intrinsics("", 640, 480, "camera.color_intrinsics");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  auto k = parse_intrinsics(" 615.5, 616 ,320.25,240", 640, 480, "camera.color_intrinsics");
  ASSERT_TRUE(k.ok()) << k.error().detail;
  ASSERT_TRUE(k->has_value());
  EXPECT_EQ((*k)->fx, 615.5);
  EXPECT_EQ((*k)->fy, 616.0);
  EXPECT_EQ((*k)->cx, 320.25);
  EXPECT_EQ((*k)->cy, 240.0);
  EXPECT_EQ((*k)->width, 640);
  EXPECT_EQ((*k)->height, 480);
  EXPECT_FALSE((*k)->has_distortion());
  for (const char* bad : {"615,615,320", "615,615,320,240,1", "a,b,c,d", "615,,320,240",
                          "615,615,320,240,", "nan,615,320,240", "-5,615,320,240"}) {
    auto r = parse_intrinsics(bad, 640, 480, "camera.depth_intrinsics");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().detail.rfind("camera.depth_intrinsics", 0), 0u) << r.error().detail;
  }
}

TEST(CameraConfig, ParsesExtrinsics) {
  auto identity = parse_extrinsics("0,0,0,0,0,0,1", "camera.depth_to_color");
  ASSERT_TRUE(identity.ok());
  EXPECT_LT(identity->log().norm(), 1e-12);
  auto T = parse_extrinsics("0.025,-0.001,0.002,0,0,0.7071068,0.7071068", "camera.depth_to_color");
  ASSERT_TRUE(T.ok()) << T.error().detail;
  EXPECT_NEAR(T->translation().x(), 0.025, 1e-15);
  EXPECT_NEAR(T->translation().y(), -0.001, 1e-15);
  const Eigen::Vector3d x_rotated = T->rotation() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x_rotated.y(), 1.0, 1e-6);  // 90 degrees about z
  auto not_unit = parse_extrinsics("0,0,0,0,0,0,2", "camera.depth_to_color");
  ASSERT_FALSE(not_unit.ok());
  EXPECT_NE(not_unit.error().detail.find("unit norm"), std::string::npos);
  EXPECT_FALSE(parse_extrinsics("0,0,0,0,0,1", "camera.depth_to_color").ok());
  EXPECT_FALSE(parse_extrinsics("", "camera.depth_to_color").ok());
}

namespace cam = splatmap::camera;

const std::vector<cam::StreamMode> kOffered = {
    {kYuyv, 640, 480, 30},  {kYuyv, 640, 480, 15}, {kYuyv, 640, 480, 60},
    {kMjpg, 1280, 720, 30}, {kMjpg, 640, 480, 30}, {kZ16, 848, 480, 90},
};

TEST(ChooseMode, FormatsInPreferenceOrderExactSizeNearestRateAtOrAbove) {
  auto m = cam::choose_mode(kOffered, {{kMjpg, kYuyv}, 640, 480, 20}, "/dev/video4");
  ASSERT_TRUE(m.ok()) << m.error().detail;
  EXPECT_EQ(m->fourcc, kMjpg);  // offered at 640x480 and preferred; only 30 Hz there
  EXPECT_EQ(m->fps, 30);
  m = cam::choose_mode(kOffered, {{kYuyv}, 640, 480, 20}, "/dev/video4");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->fps, 30);  // nearest at or above 20 among 30, 15, 60
  m = cam::choose_mode(kOffered, {{kYuyv}, 640, 480, 100}, "/dev/video4");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->fps, 60);  // none at or above: the highest
  m = cam::choose_mode(kOffered, {{kYuyv}, 640, 480, 29.97}, "/dev/video4");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->fps, 30);
}

TEST(ChooseMode, ZeroMeansAny) {
  auto m = cam::choose_mode(kOffered, {{kMjpg}, 0, 0, 30}, "/dev/video4");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->width, 1280);  // the first size offered for MJPG
  m = cam::choose_mode(kOffered, {{kZ16}, 0, 480, 0}, "/dev/video2");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->width, 848);
  EXPECT_EQ(m->fps, 90);
  m = cam::choose_mode(kOffered, {{}, 0, 0, 0}, "/dev/video4");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->fourcc, kYuyv);
  EXPECT_EQ(m->fps, 60);  // any rate: the highest
}

TEST(ChooseMode, ErrorListsEveryOfferedModeAndTheDevice) {
  auto m = cam::choose_mode(kOffered, {{kYuyv, kMjpg}, 1920, 1080, 30}, "/dev/video4 (D435)");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kInvalidArgument);
  const std::string& d = m.error().detail;
  EXPECT_NE(d.find("/dev/video4 (D435)"), std::string::npos) << d;
  EXPECT_NE(d.find("YUYV/MJPG 1920x1080 @30"), std::string::npos) << d;
  EXPECT_NE(d.find("YUYV 640x480@30, YUYV 640x480@15, YUYV 640x480@60, MJPG 1280x720@30, "
                   "MJPG 640x480@30, Z16  848x480@90"),
            std::string::npos)
      << d;
  auto none = cam::choose_mode({}, {{kZ16}, 0, 0, 0}, "/dev/video2");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().detail.find("no modes"), std::string::npos);
}

TEST(ChooseMode, FourccText) {
  EXPECT_EQ(cam::fourcc_text(kYuyv), "YUYV");
  EXPECT_EQ(cam::fourcc_text(kZ16), "Z16 ");
  EXPECT_EQ(cam::fourcc_text(fourcc('G', 'R', 'E', 1)), "GRE?");
}

}  // namespace
}  // namespace splatmap
