#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "drivers/dataset/tum_source.hpp"
#include "tests/drivers/temp_dataset.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;
using test::open_tum;
using test::TempDir;

struct Delivery {
  std::vector<int64_t> indices;       // of delivered frames
  std::vector<ErrorCode> skip_codes;  // of skipped frames, in order
  std::vector<std::string> skip_details;
};

Delivery drain(FrameSource& src) {
  Delivery d;
  RgbdFrame frame;
  for (int guard = 0; guard < 1000; ++guard) {
    const ReadResult r = src.next(frame);
    if (r.status == ReadStatus::kEnd) break;
    if (r.status == ReadStatus::kSkipped) {
      d.skip_codes.push_back(r.error->code);
      d.skip_details.push_back(r.error->detail);
      continue;
    }
    EXPECT_FALSE(validate_frame(frame).has_value());
    EXPECT_NEAR(frame.rgb.at<cv::Vec3b>(0, 0)[0], 200 - frame.index, 2) << "channel order: RGB";
    EXPECT_NEAR(frame.depth_m.at<float>(0, 0), test::frame_depth_m(static_cast<int>(frame.index)),
                1e-4);
    d.indices.push_back(frame.index);
  }
  return d;
}

// Builds 5 good frames, lets `spoil` break frame 2, and checks that exactly frame 2 is skipped
// with `code`, counted, and that frames 0, 1, 3, 4 still arrive.
void expect_frame_2_skipped(ErrorCode code, const std::function<void(const fs::path&)>& spoil,
                            const std::string& ext = ".png") {
  TempDir dir;
  test::make_tum_folder(dir.path(), 5, ext);
  spoil(dir.path());
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  const Delivery d = drain(*src);
  EXPECT_EQ(d.indices, (std::vector<int64_t>{0, 1, 3, 4}));
  ASSERT_EQ(d.skip_codes.size(), 1u);
  EXPECT_EQ(d.skip_codes[0], code) << d.skip_details[0];
  EXPECT_EQ(src->stats().frames_delivered, 4);
  EXPECT_EQ(src->stats().frames_skipped, 1);
  EXPECT_EQ(src->stats().skipped(code), 1);
  RgbdFrame frame;
  EXPECT_EQ(src->next(frame).status, ReadStatus::kEnd);  // stays at the end
}

TEST(TumSourceBadInput, MissingColourFile) {
  expect_frame_2_skipped(ErrorCode::kMissingFile,
                         [](const fs::path& r) { fs::remove(r / test::rgb_name(2, ".png")); });
}

TEST(TumSourceBadInput, MissingDepthFile) {
  expect_frame_2_skipped(ErrorCode::kMissingFile,
                         [](const fs::path& r) { fs::remove(r / test::depth_name(2)); });
}

TEST(TumSourceBadInput, DirectoryInPlaceOfFileIsUnreadable) {
  expect_frame_2_skipped(ErrorCode::kUnreadable, [](const fs::path& r) {
    fs::remove(r / test::rgb_name(2, ".png"));
    fs::create_directory(r / test::rgb_name(2, ".png"));
  });
}

TEST(TumSourceBadInput, GarbagePng) {
  expect_frame_2_skipped(ErrorCode::kCorruptImage, [](const fs::path& r) {
    test::write_text(r / test::rgb_name(2, ".png"), "this is not an image at all");
  });
}

TEST(TumSourceBadInput, TruncatedPng) {
  expect_frame_2_skipped(ErrorCode::kCorruptImage,
                         [](const fs::path& r) { test::truncate_file(r / test::depth_name(2)); });
}

TEST(TumSourceBadInput, TruncatedJpeg) {
  expect_frame_2_skipped(
      ErrorCode::kCorruptImage,
      [](const fs::path& r) { test::truncate_file(r / test::rgb_name(2, ".jpg")); }, ".jpg");
}

TEST(TumSourceBadInput, WrongImageSize) {
  expect_frame_2_skipped(ErrorCode::kWrongSize, [](const fs::path& r) {
    test::write_color(r / test::rgb_name(2, ".png"), 2, cv::Size(test::kWidth * 2, test::kHeight));
  });
}

TEST(TumSourceBadInput, EightBitDepth) {
  expect_frame_2_skipped(ErrorCode::kBadDepthFormat, [](const fs::path& r) {
    ASSERT_TRUE(cv::imwrite((r / test::depth_name(2)).string(),
                            cv::Mat(test::kHeight, test::kWidth, CV_8UC1, cv::Scalar(7))));
  });
}

TEST(TumSourceBadInput, NonMonotonicTimestamp) {
  expect_frame_2_skipped(ErrorCode::kNonMonotonicTime, [](const fs::path& r) {
    std::string assoc;
    for (int i = 0; i < 5; ++i) {
      const double t = i == 2 ? test::frame_time_s(0) : test::frame_time_s(i);
      assoc += std::to_string(t) + " " + test::rgb_name(i, ".png") + " " + std::to_string(t) + " " +
               test::depth_name(i) + "\n";
    }
    test::write_text(r / "associations.txt", assoc);
  });
}

TEST(TumSourceBadInput, MissingDepthPartner) {
  expect_frame_2_skipped(ErrorCode::kMissingDepth, [](const fs::path& r) {
    fs::remove(r / "associations.txt");
    std::string rgb = "# colour\n", depth = "# depth\n";
    for (int i = 0; i < 5; ++i) {
      rgb += std::to_string(test::frame_time_s(i)) + " " + test::rgb_name(i, ".png") + "\n";
      if (i != 2) depth += std::to_string(test::frame_time_s(i)) + " " + test::depth_name(i) + "\n";
    }
    test::write_text(r / "rgb.txt", rgb);
    test::write_text(r / "depth.txt", depth);
  });
}

TEST(TumSourceBadInput, ErrorDetailNamesTheFile) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 2);
  fs::remove(dir.path() / test::rgb_name(1, ".png"));
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  const Delivery d = drain(*src);
  ASSERT_EQ(d.skip_details.size(), 1u);
  EXPECT_NE(d.skip_details[0].find("rgb/1.png"), std::string::npos) << d.skip_details[0];
}

TEST(TumSourceOpen, FailsClearlyOnBadFolders) {
  TempDir dir;
  auto missing = TumSource::open({.path = dir.path() / "nope"});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kMissingFile);

  test::write_text(dir.path() / "camera.yaml", test::camera_yaml());
  auto no_index = TumSource::open({.path = dir.path()});
  ASSERT_FALSE(no_index);
  EXPECT_EQ(no_index.error().code, ErrorCode::kMissingFile);
  EXPECT_NE(no_index.error().detail.find("rgb.txt"), std::string::npos);

  test::write_text(dir.path() / "associations.txt", "1.0 rgb/a.png depth/a.png\n");
  auto bad_index = TumSource::open({.path = dir.path()});
  ASSERT_FALSE(bad_index);
  EXPECT_EQ(bad_index.error().code, ErrorCode::kParseError);
  EXPECT_NE(bad_index.error().detail.find("line 1"), std::string::npos);

  test::write_text(dir.path() / "associations.txt", "");
  test::write_text(dir.path() / "camera.yaml", "width: 32\nheight: [\n");
  auto bad_yaml = TumSource::open({.path = dir.path()});
  ASSERT_FALSE(bad_yaml);
  EXPECT_EQ(bad_yaml.error().code, ErrorCode::kParseError);

  TumConfig bad_config{.path = dir.path(), .max_dt_s = -1.0};
  auto invalid = TumSource::open(bad_config);
  ASSERT_FALSE(invalid);
  EXPECT_NE(invalid.error().detail.find("max_dt_s"), std::string::npos);
}

}  // namespace
}  // namespace splatmap
