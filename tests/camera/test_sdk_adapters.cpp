// The SDK adapters without hardware: what they say when the device is not there. Each test is
// compiled only where the build found the SDK.

#include <gtest/gtest.h>

#include <string>

#include "drivers/camera/camera_config.hpp"

#ifdef SPLATMAP_HAVE_LIBCAMERA
#include "drivers/camera/libcamera_device.hpp"
#endif
#ifdef SPLATMAP_HAVE_OPENNI2
#include "drivers/camera/openni2_source.hpp"
#endif

namespace splatmap {
namespace {

#ifdef SPLATMAP_HAVE_LIBCAMERA
TEST(LibcameraDevice, MissingCameraIsGoneAndSaysWhatWasFound) {
  const std::string id = "/base/splatmap/no-such-camera";
  auto device = camera::make_libcamera_device(id);
  EXPECT_NE(device->name().find(id), std::string::npos);
  const Status s = device->open();
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kDeviceGone);
  const bool none = s->detail == "libcamera: no cameras";
  const bool listed = s->detail.find("no camera '" + id + "'; found: ") != std::string::npos;
  EXPECT_TRUE(none || listed) << s->detail;
  // The shared camera manager is released and can start again.
  const Status again = device->open();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->detail, s->detail);
}

TEST(LibcameraDevice, StartBeforeOpenIsRefused) {
  auto device = camera::make_libcamera_device("");
  const Status s = device->start({});
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kInvalidArgument);
  device->close();  // closing a device that never opened is harmless
}
#endif

#ifdef SPLATMAP_HAVE_OPENNI2
TEST(Openni2Source, MissingRecordingIsGoneAndNamesThePath) {
  const std::string path = "/nonexistent/splatmap_test.oni";
  for (int attempt = 0; attempt < 2; ++attempt) {  // initialize/shutdown pair up
    auto source = open_openni2_source(path, CameraConfig{});
    ASSERT_FALSE(source.ok());
    EXPECT_EQ(source.error().code, ErrorCode::kDeviceGone);
    EXPECT_NE(source.error().detail.find("openni2: cannot open " + path), std::string::npos)
        << source.error().detail;
    EXPECT_EQ(source.error().detail.find('\n'), std::string::npos) << source.error().detail;
  }
}
#endif

}  // namespace
}  // namespace splatmap
