// Camera pixel formats against known images: YUYV (BT.601 limited range), MJPG, RGB24/BGR24
// with row padding, Z16 little-endian to metres.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "drivers/camera/pixel_convert.hpp"

namespace splatmap::camera {
namespace {

/// A colourful RGB image, constant over horizontal pixel pairs (so 4:2:2 loses no chroma).
cv::Mat test_rgb(int width, int height) {
  cv::Mat rgb(height, width, CV_8UC3);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const int p = u / 2;
      rgb.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uint8_t>((p * 37 + v * 5) % 256),
                                          static_cast<uint8_t>((p * 11 + v * 23) % 256),
                                          static_cast<uint8_t>((255 - p * 7 - v * 3 + 512) % 256));
    }
  }
  return rgb;
}

uint8_t clamp_u8(double x) { return static_cast<uint8_t>(std::clamp(std::lround(x), 0L, 255L)); }

/// Forward BT.601 limited range (Y 16..235, Cb/Cr 16..240), rows `stride` bytes apart.
std::vector<uint8_t> to_yuyv(const cv::Mat& rgb, int stride) {
  std::vector<uint8_t> out(static_cast<size_t>(stride) * rgb.rows, 0xAB);
  for (int v = 0; v < rgb.rows; ++v) {
    for (int u = 0; u < rgb.cols; u += 2) {
      double y[2], cb = 0, cr = 0;
      for (int k = 0; k < 2; ++k) {
        const cv::Vec3b p = rgb.at<cv::Vec3b>(v, u + k);
        const double r = p[0], g = p[1], b = p[2];
        y[k] = 16 + 0.257 * r + 0.504 * g + 0.098 * b;
        cb += 0.5 * (128 - 0.148 * r - 0.291 * g + 0.439 * b);
        cr += 0.5 * (128 + 0.439 * r - 0.368 * g - 0.071 * b);
      }
      uint8_t* q = out.data() + static_cast<size_t>(stride) * v + 2 * u;
      q[0] = clamp_u8(y[0]);
      q[1] = clamp_u8(cb);
      q[2] = clamp_u8(y[1]);
      q[3] = clamp_u8(cr);
    }
  }
  return out;
}

int max_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  double m = 0;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::minMaxLoc(diff.reshape(1), nullptr, &m);
  return static_cast<int>(m);
}

TEST(PixelConvert, YuyvMatchesBt601LimitedRangeWithin3Levels) {
  const cv::Mat rgb = test_rgb(64, 32);
  for (int stride : {0, 64 * 2 + 16}) {
    const std::vector<uint8_t> yuyv = to_yuyv(rgb, stride == 0 ? 64 * 2 : stride);
    cv::Mat out;
    ASSERT_FALSE(decode_color(ColorFormat::kYuyv, yuyv, 64, 32, stride, out).has_value());
    ASSERT_EQ(out.type(), CV_8UC3);
    ASSERT_EQ(out.size(), rgb.size());
    // Quantisation of Y (219 levels) and chroma (224 levels) in the round trip: <= 3 levels.
    EXPECT_LE(max_abs_diff(out, rgb), 3) << "stride " << stride;
  }
}

TEST(PixelConvert, YuyvLimitedRangeBlackAndWhite) {
  // Y=16 is black and Y=235 white in limited range (a full-range decoder would give 16 and 235).
  const std::vector<uint8_t> yuyv = {16, 128, 16, 128, 235, 128, 235, 128};
  cv::Mat out;
  ASSERT_FALSE(decode_color(ColorFormat::kYuyv, yuyv, 2, 2, 0, out).has_value());
  EXPECT_LE(out.at<cv::Vec3b>(0, 0)[0], 1);
  EXPECT_GE(out.at<cv::Vec3b>(1, 1)[1], 254);
}

TEST(PixelConvert, ShortBuffersAreWrongSize) {
  const std::vector<uint8_t> bytes(64 * 32 * 2 - 1);
  cv::Mat out;
  Status s = decode_color(ColorFormat::kYuyv, bytes, 64, 32, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kWrongSize);
  s = decode_color(ColorFormat::kRgb24, std::vector<uint8_t>(64 * 3 * 32 - 1), 64, 32, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kWrongSize);
  // Padded rows: the last row needs only its pixels, not the padding.
  EXPECT_FALSE(
      decode_color(ColorFormat::kBgr24, std::vector<uint8_t>(200 * 31 + 64 * 3), 64, 32, 200, out)
          .has_value());
  s = decode_z16(std::vector<uint8_t>(10), 4, 2, 0, 0.001, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kWrongSize);
  s = decode_color(ColorFormat::kYuyv, std::vector<uint8_t>(100), 3, 2, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kInvalidArgument);  // odd YUYV width
}

TEST(PixelConvert, Rgb24AndBgr24WithStrideAreExact) {
  const cv::Mat rgb = test_rgb(20, 10);
  const int stride = 20 * 3 + 4;
  std::vector<uint8_t> rgb_bytes(stride * 10, 0x55), bgr_bytes(stride * 10, 0x55);
  for (int v = 0; v < 10; ++v) {
    for (int u = 0; u < 20; ++u) {
      const cv::Vec3b p = rgb.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        rgb_bytes[v * stride + 3 * u + c] = p[c];
        bgr_bytes[v * stride + 3 * u + c] = p[2 - c];
      }
    }
  }
  cv::Mat out;
  ASSERT_FALSE(decode_color(ColorFormat::kRgb24, rgb_bytes, 20, 10, stride, out).has_value());
  EXPECT_EQ(max_abs_diff(out, rgb), 0);
  const uint8_t* data = out.data;
  ASSERT_FALSE(decode_color(ColorFormat::kBgr24, bgr_bytes, 20, 10, stride, out).has_value());
  EXPECT_EQ(max_abs_diff(out, rgb), 0);
  EXPECT_EQ(out.data, data);  // same size: buffer reused
}

TEST(PixelConvert, MjpegDecodesToRgb) {
  cv::Mat rgb(48, 64, CV_8UC3);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) rgb.at<cv::Vec3b>(v, u) = cv::Vec3b(u * 4, v * 5, 200);
  }
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 98}));
  cv::Mat out;
  ASSERT_FALSE(decode_color(ColorFormat::kMjpeg, jpeg, 64, 48, 0, out).has_value());
  cv::Mat diff;
  cv::absdiff(out, rgb, diff);
  // Smooth image at quality 98: mean error well under 2 levels per channel (B=200 stays blue).
  EXPECT_LT(cv::mean(diff.reshape(1))[0], 2.0);
  EXPECT_GT(out.at<cv::Vec3b>(10, 10)[2], 190);

  Status s = decode_color(ColorFormat::kMjpeg, jpeg, 640, 480, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kCorruptImage);
  EXPECT_NE(s->detail.find("64x48"), std::string::npos) << s->detail;
  const std::vector<uint8_t> garbage(500, 0x42);
  s = decode_color(ColorFormat::kMjpeg, garbage, 64, 48, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kCorruptImage);
  s = decode_color(ColorFormat::kMjpeg, {}, 64, 48, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kCorruptImage);
}

// Found by fuzzing (fuzz_pixels, tests/fuzz/regressions/pixels): a frame header declaring
// 9480 x 34054 in a 423-byte frame made OpenCV allocate about 1 GB and decode for 4 s. The
// declared size is now checked before decoding, so the frame is refused without either.
TEST(PixelConvert, MjpegDeclaringAnotherSizeIsRefusedBeforeDecoding) {
  const cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar(10, 100, 200));
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  size_t sof = 0;  // the baseline frame header OpenCV writes
  for (size_t i = 2; i + 1 < jpeg.size() && sof == 0; ++i) {
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xC0) sof = i;
  }
  ASSERT_GT(sof, 0u);
  std::vector<uint8_t> huge = jpeg;
  huge[sof + 5] = 0x85, huge[sof + 6] = 0x06;  // height 34054
  huge[sof + 7] = 0x25, huge[sof + 8] = 0x08;  // width 9480
  cv::Mat out;
  const Status s = decode_color(ColorFormat::kMjpeg, huge, 64, 48, 0, out);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->code, ErrorCode::kCorruptImage);
  EXPECT_NE(s->detail.find("declares 9480x34054, expected 64x48"), std::string::npos) << s->detail;
  EXPECT_TRUE(out.empty());  // nothing decoded
  // Fill bytes before a marker are allowed; the unchanged frame still decodes.
  std::vector<uint8_t> filled = jpeg;
  filled.insert(filled.begin() + 2, 0xFF);
  EXPECT_FALSE(decode_color(ColorFormat::kMjpeg, filled, 64, 48, 0, out).has_value());
  EXPECT_EQ(out.size(), cv::Size(64, 48));
}

TEST(PixelConvert, Z16LittleEndianTimesUnit) {
  // Row 0: 0, 1000, 65535, 1; row 1 after 2 padding bytes: 256, 2.
  const std::vector<uint8_t> bytes = {0x00, 0x00, 0xE8, 0x03, 0xFF, 0xFF, 0x01, 0x00, 0x99,
                                      0x99, 0x00, 0x01, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00};
  cv::Mat d;
  ASSERT_FALSE(decode_z16(bytes, 4, 2, 10, 0.001, d).has_value());
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_EQ(d.at<float>(0, 0), 0.0f);
  EXPECT_EQ(d.at<float>(0, 1), 1.0f);
  EXPECT_EQ(d.at<float>(0, 2), 65.535f);
  EXPECT_EQ(d.at<float>(0, 3), 0.001f);
  EXPECT_EQ(d.at<float>(1, 0), 0.256f);
  EXPECT_EQ(d.at<float>(1, 1), 0.002f);
  ASSERT_FALSE(decode_z16(bytes, 4, 2, 10, 0.0001, d).has_value());
  EXPECT_EQ(d.at<float>(0, 1), 0.1f);
  EXPECT_TRUE(decode_z16(bytes, 4, 2, 10, 0.0, d).has_value());
}

TEST(PixelConvert, FormatNames) {
  EXPECT_STREQ(color_format_name(ColorFormat::kYuyv), "yuyv");
  EXPECT_STREQ(color_format_name(ColorFormat::kMjpeg), "mjpg");
  EXPECT_STREQ(color_format_name(ColorFormat::kRgb24), "rgb24");
  EXPECT_STREQ(color_format_name(ColorFormat::kBgr24), "bgr24");
}

}  // namespace
}  // namespace splatmap::camera
