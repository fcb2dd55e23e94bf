#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "drivers/dataset/image_decode.hpp"

namespace splatmap {
namespace {

std::vector<uint8_t> encode(const std::string& ext) {
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(ext, cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3)), bytes));
  return bytes;
}

TEST(ImageComplete, AcceptsWholeFilesAndZeroPadding) {
  for (const char* ext : {".png", ".jpg"}) {
    std::vector<uint8_t> bytes = encode(ext);
    EXPECT_FALSE(check_image_complete(bytes, "x").has_value()) << ext;
    bytes.resize(bytes.size() + 7, 0);  // padded to a block size by some writers
    EXPECT_FALSE(check_image_complete(bytes, "x").has_value()) << ext;
  }
}

TEST(ImageComplete, RejectsTruncatedAndForeignData) {
  for (const char* ext : {".png", ".jpg"}) {
    std::vector<uint8_t> bytes = encode(ext);
    bytes.pop_back();
    const Status s = check_image_complete(bytes, "dir/img");
    ASSERT_TRUE(s.has_value()) << ext;
    EXPECT_EQ(s->code, ErrorCode::kCorruptImage);
    EXPECT_NE(s->detail.find("dir/img"), std::string::npos);
  }
  std::vector<uint8_t> bmp;
  ASSERT_TRUE(cv::imencode(".bmp", cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)), bmp));
  EXPECT_TRUE(check_image_complete(bmp, "x").has_value());
  EXPECT_TRUE(check_image_complete({}, "x").has_value());
}

}  // namespace
}  // namespace splatmap
