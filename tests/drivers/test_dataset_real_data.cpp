// The dataset sources on the real sequences in SPLATMAP_DATA_DIR (see its README.md).

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/trajectory/trajectory.hpp"
#include "drivers/dataset/tum_index.hpp"
#include "drivers/dataset/tum_source.hpp"
#include "tests/drivers/temp_dataset.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

constexpr char kFr1[] = "tum_fr1_rpy_f200-299";
constexpr char kIcl[] = "o3d_icl_livingroom_synth5";
constexpr char kSevenScenes[] = "7scenes_redkitchen_f150-199_png";
// Plausible Kinect v1 depth for these indoor scenes, metres.
constexpr float kMinPlausibleDepthM = 0.3f;
constexpr float kMaxPlausibleDepthM = 6.0f;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::unique_ptr<TumSource> open_tum(const fs::path& root) {
  auto src = TumSource::open({.path = root});
  if (!src) ADD_FAILURE() << src.error().to_string();
  return src ? std::move(*src) : nullptr;
}

// Median of the valid (> 0) depths of a frame.
float median_valid_depth_m(const cv::Mat& depth_m) {
  std::vector<float> valid;
  for (int v = 0; v < depth_m.rows; ++v) {
    for (int u = 0; u < depth_m.cols; ++u) {
      const float d = depth_m.at<float>(v, u);
      if (d > 0.0f) valid.push_back(d);
    }
  }
  if (valid.empty()) return 0.0f;
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  return valid[valid.size() / 2];
}

TEST(TumRealData, Fr1RpyDeliversAllFramesWithCameraDepthAndGroundTruth) {
  SKIP_WITHOUT_DATA(kFr1);
  const fs::path root = test::data_path(kFr1);
  auto src = open_tum(root);
  ASSERT_TRUE(src);
  const PinholeCamera& cam = src->info().camera;
  EXPECT_DOUBLE_EQ(cam.fx, 517.3);  // camera.yaml
  EXPECT_DOUBLE_EQ(cam.cy, 255.3);
  EXPECT_FALSE(cam.has_distortion()) << "fr1 colour is distorted; frames come undistorted";
  EXPECT_EQ(src->info().num_frames, 100);
  EXPECT_TRUE(src->info().has_ground_truth);

  auto gt = parse_tum_trajectory(read_text(root / "groundtruth.txt"));
  ASSERT_TRUE(gt);
  std::sort(gt->begin(), gt->end(), [](auto& a, auto& b) { return a.t_s < b.t_s; });

  RgbdFrame frame;
  int delivered = 0;
  while (src->next(frame).status == ReadStatus::kFrame) {
    ASSERT_FALSE(validate_frame(frame).has_value());
    EXPECT_EQ(frame.index, delivered);
    EXPECT_FALSE(frame.camera.has_distortion());
    const float median_m = median_valid_depth_m(frame.depth_m);
    EXPECT_GT(median_m, kMinPlausibleDepthM) << frame.index;
    EXPECT_LT(median_m, kMaxPlausibleDepthM) << frame.index;
    ASSERT_TRUE(frame.T_w_c_gt) << frame.index;
    auto expected = interpolate_pose(*gt, frame.t_s, 0.1);
    ASSERT_TRUE(expected);
    EXPECT_LT((expected->inverse() * *frame.T_w_c_gt).log().norm(), 1e-9);
    ++delivered;
  }
  EXPECT_EQ(delivered, 100);
  EXPECT_EQ(src->stats().frames_skipped, 0);
  EXPECT_NEAR(frame.t_s, 1305031239.493720, 1e-5) << "last colour timestamp";
}

TEST(TumRealData, Fr1RpyAssociationFromListsMatchesAssociationsTxt) {
  SKIP_WITHOUT_DATA(kFr1);
  const fs::path root = test::data_path(kFr1);
  auto rgb = parse_tum_list(read_text(root / "rgb.txt"));
  auto depth = parse_tum_list(read_text(root / "depth.txt"));
  auto assoc = parse_tum_associations(read_text(root / "associations.txt"));
  ASSERT_TRUE(rgb && depth && assoc);
  const auto paired = associate_tum(*rgb, *depth, 0.02);
  ASSERT_EQ(paired.size(), assoc->size());
  for (size_t i = 0; i < paired.size(); ++i) {
    EXPECT_EQ(paired[i].rgb.path, (*assoc)[i].rgb.path);
    ASSERT_TRUE(paired[i].depth) << i;
    EXPECT_EQ(paired[i].depth->path, (*assoc)[i].depth->path) << i;
    EXPECT_LE(std::abs(paired[i].depth->t_s - paired[i].rgb.t_s), 0.02);
  }

  // The source on a copy without associations.txt delivers the same depth for every frame.
  test::TempDir copy;
  for (const char* f : {"rgb.txt", "depth.txt", "camera.yaml", "groundtruth.txt"}) {
    fs::copy_file(root / f, copy.path() / f);
  }
  fs::create_directory_symlink(root / "rgb", copy.path() / "rgb");
  fs::create_directory_symlink(root / "depth", copy.path() / "depth");
  auto from_assoc = open_tum(root);
  auto from_lists = open_tum(copy.path());
  ASSERT_TRUE(from_assoc && from_lists);
  RgbdFrame a, b;
  int same = 0;
  while (from_assoc->next(a).status == ReadStatus::kFrame) {
    ASSERT_EQ(from_lists->next(b).status, ReadStatus::kFrame);
    EXPECT_EQ(a.t_s, b.t_s);
    same += cv::norm(a.depth_m, b.depth_m, cv::NORM_INF) == 0.0;
  }
  EXPECT_EQ(same, 100);
  EXPECT_EQ(from_lists->next(b).status, ReadStatus::kEnd);
}

TEST(TumRealData, IclJpegFixtureLoads) {
  SKIP_WITHOUT_DATA(kIcl);
  auto src = open_tum(test::data_path(kIcl));
  ASSERT_TRUE(src);
  EXPECT_DOUBLE_EQ(src->info().camera.fx, 525.0);
  RgbdFrame frame;
  int delivered = 0;
  while (src->next(frame).status == ReadStatus::kFrame) {
    ASSERT_FALSE(validate_frame(frame).has_value());
    cv::Scalar mean, stddev;
    cv::meanStdDev(frame.rgb, mean, stddev);
    EXPECT_GT(stddev[0], 1.0) << "a real picture, not a constant image";
    EXPECT_TRUE(frame.T_w_c_gt);
    ++delivered;
  }
  EXPECT_EQ(delivered, 5);
  EXPECT_EQ(src->stats().frames_skipped, 0);
}

TEST(TumRealData, SevenScenesLoads) {
  SKIP_WITHOUT_DATA(kSevenScenes);
  auto src = open_tum(test::data_path(kSevenScenes));
  ASSERT_TRUE(src);
  EXPECT_DOUBLE_EQ(src->info().camera.fx, 585.0);
  EXPECT_NEAR(src->info().nominal_rate_hz, 30.0, 0.01);
  RgbdFrame frame;
  int delivered = 0;
  while (src->next(frame).status == ReadStatus::kFrame) {
    ASSERT_FALSE(validate_frame(frame).has_value());
    const float median_m = median_valid_depth_m(frame.depth_m);
    EXPECT_GT(median_m, kMinPlausibleDepthM);
    EXPECT_LT(median_m, kMaxPlausibleDepthM);
    EXPECT_TRUE(frame.T_w_c_gt);
    ++delivered;
  }
  EXPECT_EQ(delivered, 50);
  EXPECT_EQ(src->stats().frames_skipped, 0);
}

}  // namespace
}  // namespace splatmap
