#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "drivers/dataset/tum_camera.hpp"
#include "drivers/dataset/tum_index.hpp"
#include "drivers/dataset/tum_source.hpp"
#include "tests/drivers/temp_dataset.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;
using test::open_tum;
using test::TempDir;

TEST(TumAssociate, TakesNearestDepthWithinTolerance) {
  const std::vector<StampedPath> rgb = {{1.0, "a"}, {2.0, "b"}, {3.0, "c"}, {4.0, "d"}};
  // Unsorted on purpose; 3.0 has candidates 2.985 (nearer) and 3.019.
  const std::vector<StampedPath> depth = {
      {3.019, "z3b"}, {1.01, "z1"}, {2.03, "z2"}, {2.985, "z3a"}, {4.0201, "z4"}};
  const auto entries = associate_tum(rgb, depth, 0.02);
  ASSERT_EQ(entries.size(), 4u);
  ASSERT_TRUE(entries[0].depth);
  EXPECT_EQ(entries[0].depth->path, "z1");
  EXPECT_FALSE(entries[1].depth) << "2.03 is 0.03 s away, beyond the 0.02 s tolerance";
  ASSERT_TRUE(entries[2].depth);
  EXPECT_EQ(entries[2].depth->path, "z3a");
  EXPECT_FALSE(entries[3].depth);
  EXPECT_EQ(entries[3].rgb.path, "d");
  EXPECT_TRUE(associate_tum(rgb, depth, 0.05)[1].depth) << "a wider tolerance accepts it";
}

TEST(TumIndex, ParsesListsWithCommentsAndRejectsBadLines) {
  auto list = parse_tum_list("# header\n\n1.5 rgb/1.png\r\n2.5 rgb/2.png extra\n");
  ASSERT_TRUE(list) << list.error().to_string();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_DOUBLE_EQ((*list)[1].t_s, 2.5);
  EXPECT_EQ((*list)[0].path, "rgb/1.png");
  auto bad = parse_tum_list("1.0 a\nx1.0 b\n");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().detail.find("line 2"), std::string::npos);
}

TEST(TumCamera, PresetsAndYaml) {
  auto fr2 = tum_preset_camera("fr2");
  ASSERT_TRUE(fr2);
  EXPECT_DOUBLE_EQ(fr2->fx, 520.9);
  EXPECT_DOUBLE_EQ(fr2->cy, 249.7);
  EXPECT_DOUBLE_EQ(fr2->distortion[4], 0.9172);
  auto fr3 = tum_preset_camera("fr3");
  ASSERT_TRUE(fr3);
  EXPECT_FALSE(fr3->has_distortion());
  EXPECT_FALSE(tum_preset_camera("fr4"));

  auto file = parse_camera_yaml(test::camera_yaml(
      "depth_factor: 1000  # mm\ndistortion_k1_k2_p1_p2_k3: [0.1, -0.2, 0.0, 0.0, 0.05]\n"));
  ASSERT_TRUE(file) << file.error().to_string();
  EXPECT_DOUBLE_EQ(file->camera.fy, 31.0);
  EXPECT_EQ(file->camera.width, test::kWidth);
  EXPECT_DOUBLE_EQ(*file->depth_factor, 1000.0);
  EXPECT_DOUBLE_EQ(file->camera.distortion[1], -0.2);
  auto no_fx = parse_camera_yaml("width: 640\nheight: 480\nfy: 1\ncx: 1\ncy: 1\n");
  ASSERT_FALSE(no_fx);
  EXPECT_NE(no_fx.error().detail.find("fx"), std::string::npos);
  EXPECT_FALSE(parse_camera_yaml(test::camera_yaml("distortion_k1_k2_p1_p2_k3: [0.1, 0.2]\n")));
  EXPECT_FALSE(parse_camera_yaml("width: 640\nheight: abc\nfx: 1\nfy: 1\ncx: 1\ncy: 1\n"));
}

TEST(TumSource, DeliversFramesWithTimesCameraAndDepthScale) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 3);
  test::write_text(dir.path() / "camera.yaml", test::camera_yaml("depth_factor: 2500\n"));
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  EXPECT_EQ(src->info().num_frames, 3);
  EXPECT_NEAR(src->info().nominal_rate_hz, 30.0, 1e-3);
  EXPECT_FALSE(src->info().has_ground_truth);
  EXPECT_DOUBLE_EQ(src->info().camera.fx, 30.0);
  RgbdFrame frame;
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(frame.index, 1);
  EXPECT_NEAR(frame.t_s, test::frame_time_s(1), 1e-6);
  EXPECT_DOUBLE_EQ(frame.camera.cy, 11.5);
  EXPECT_FALSE(frame.T_w_c_gt);
  EXPECT_TRUE(frame.mask.empty());
  const cv::Vec3b rgb = frame.rgb.at<cv::Vec3b>(3, 4);
  EXPECT_EQ(rgb, cv::Vec3b(199, 100, 11));  // written as B, G, R = 11, 100, 199
  // camera.yaml's factor (2500) replaces the default 5000: depths read twice as far.
  EXPECT_NEAR(frame.depth_m.at<float>(3, 4), 2.0 * test::frame_depth_m(1), 1e-4);

  auto explicit_factor = open_tum(dir.path(), {.depth_factor = 5000.0});
  ASSERT_TRUE(explicit_factor);
  ASSERT_EQ(explicit_factor->next(frame).status, ReadStatus::kFrame);
  EXPECT_NEAR(frame.depth_m.at<float>(3, 4), test::frame_depth_m(0), 1e-4);
}

TEST(TumSource, ZeroDepthStaysInvalid) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 1);
  cv::Mat depth(test::kHeight, test::kWidth, CV_16UC1, cv::Scalar(5000));
  depth.at<uint16_t>(5, 6) = 0;
  ASSERT_TRUE(cv::imwrite((dir.path() / test::depth_name(0)).string(), depth));
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  RgbdFrame frame;
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(frame.depth_m.at<float>(5, 6), 0.0f);
  EXPECT_FLOAT_EQ(frame.depth_m.at<float>(5, 7), 1.0f);
}

TEST(TumSource, IntrinsicsChoice) {
  TempDir dir;
  const fs::path root = dir.path() / "rgbd_dataset_freiburg2_desk";
  test::make_tum_folder(root, 1);
  fs::remove(root / "camera.yaml");
  // No camera.yaml: the folder name picks fr2 (640x480), so the 32x24 frames have the wrong size.
  auto by_name = open_tum(root);
  ASSERT_TRUE(by_name);
  EXPECT_DOUBLE_EQ(by_name->info().camera.fx, 520.9);
  RgbdFrame frame;
  EXPECT_EQ(by_name->next(frame).error->code, ErrorCode::kWrongSize);

  EXPECT_DOUBLE_EQ(open_tum(root, {.intrinsics = "fr3"})->info().camera.fx, 535.4);
  EXPECT_FALSE(TumSource::open({.path = root, .intrinsics = "kinect"}));

  PinholeCamera cam;
  cam.fx = 40.0;
  cam.fy = 41.0;
  cam.cx = 16.0;
  cam.cy = 12.0;
  cam.width = test::kWidth;
  cam.height = test::kHeight;
  auto given = open_tum(root, {.camera = cam});
  ASSERT_TRUE(given);
  ASSERT_EQ(given->next(frame).status, ReadStatus::kFrame);
  EXPECT_DOUBLE_EQ(frame.camera.fy, 41.0);

  TempDir other;
  test::make_tum_folder(other.path(), 1);
  fs::remove(other.path() / "camera.yaml");
  auto unknown = TumSource::open({.path = other.path()});
  ASSERT_FALSE(unknown) << "no camera.yaml and no freiburg name: the caller must choose";
  EXPECT_NE(unknown.error().detail.find("camera.yaml"), std::string::npos);
}

TEST(TumSource, UndistortsWhenTheCameraHasDistortion) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 1);
  test::write_text(dir.path() / "camera.yaml",
                   test::camera_yaml("distortion_k1_k2_p1_p2_k3: [0.3, 0, 0, 0, 0]\n"));
  cv::Mat bgr(test::kHeight, test::kWidth, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(255));
  ASSERT_TRUE(cv::imwrite((dir.path() / test::rgb_name(0, ".png")).string(), bgr));

  auto plain = open_tum(dir.path(), {.undistort = false});
  auto undist = open_tum(dir.path());
  ASSERT_TRUE(plain && undist);
  EXPECT_TRUE(plain->info().camera.has_distortion());
  EXPECT_FALSE(undist->info().camera.has_distortion());
  RgbdFrame a, b;
  ASSERT_EQ(plain->next(a).status, ReadStatus::kFrame);
  ASSERT_EQ(undist->next(b).status, ReadStatus::kFrame);
  EXPECT_TRUE(a.camera.has_distortion());
  EXPECT_FALSE(b.camera.has_distortion());
  EXPECT_DOUBLE_EQ(b.camera.fx, a.camera.fx);
  EXPECT_GT(cv::norm(a.rgb, b.rgb, cv::NORM_L1), 0.0) << "undistortion must resample colour";
  // Barrel distortion pulls the corners in from outside the image: invalid (0) depth there.
  EXPECT_EQ(b.depth_m.at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(b.depth_m.at<float>(test::kHeight / 2, test::kWidth / 2),
                  static_cast<float>(test::frame_depth_m(0)));
}

TEST(TumSource, InterpolatesGroundTruthAndLeavesGapsEmpty) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 3);
  const double t0 = test::frame_time_s(0), t1 = test::frame_time_s(1);
  // Frame 0 lies between two samples 0.02 s apart; frame 1 in a 0.2 s gap; frame 2 after the end.
  test::write_text(dir.path() / "groundtruth.txt",
                   "# t tx ty tz qx qy qz qw\n" + std::to_string(t0 + 0.01) + " 2 0 0 0 0 0 1\n" +
                       std::to_string(t0 - 0.01) + " 1 0 0 0 0 0 1\n" + std::to_string(t1 + 0.15) +
                       " 3 0 0 0 0 0 1\n");
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  EXPECT_TRUE(src->info().has_ground_truth);
  RgbdFrame frame;
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  ASSERT_TRUE(frame.T_w_c_gt);
  EXPECT_NEAR(frame.T_w_c_gt->translation().x(), 1.5, 1e-6);
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  EXPECT_FALSE(frame.T_w_c_gt) << "gap of 0.19 s exceeds 0.1 s";
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  EXPECT_FALSE(frame.T_w_c_gt) << "outside the trajectory";
}

TEST(TumSource, LoadsMasksNamedAfterTheColourFile) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 2, ".jpg");
  fs::create_directories(dir.path() / "mask");
  for (int i = 0; i < 2; ++i) {
    cv::Mat mask(test::kHeight, test::kWidth, CV_8UC1, cv::Scalar(0));
    mask.at<uint8_t>(4, 5 + i) = 255;
    ASSERT_TRUE(cv::imwrite((dir.path() / "mask" / (std::to_string(i) + ".png")).string(), mask));
  }
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  RgbdFrame frame;
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  ASSERT_EQ(frame.mask.type(), CV_8UC1);
  EXPECT_EQ(frame.mask.at<uint8_t>(4, 6), 255);
  EXPECT_EQ(cv::countNonZero(frame.mask), 1);
}

TEST(TumSource, ReusesFrameBuffers) {
  TempDir dir;
  test::make_tum_folder(dir.path(), 2);
  auto src = open_tum(dir.path());
  ASSERT_TRUE(src);
  RgbdFrame frame;
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  const uchar* rgb_data = frame.rgb.data;
  const uchar* depth_data = frame.depth_m.data;
  ASSERT_EQ(src->next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(frame.rgb.data, rgb_data);
  EXPECT_EQ(frame.depth_m.data, depth_data);
}

}  // namespace
}  // namespace splatmap
