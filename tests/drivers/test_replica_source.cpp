#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "drivers/dataset/replica_source.hpp"
#include "tests/drivers/temp_dataset.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

constexpr double kReplicaScale = 6553.5;  // NICE-SLAM's Replica depth units per metre
constexpr int kFrames = 3;

std::string frame_file(const char* prefix, int i, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s%06d%s", prefix, i, ext);
  return name;
}

SE3 pose(int i) {
  Vector6d xi;
  xi << 0.1 * i, -0.2, 0.3 * i, 0.05 * i, 0.1, -0.02 * i;
  return SE3::exp(xi);
}

// <parent>/cam_params.json and <parent>/room0/{results/, traj.txt}, as NICE-SLAM lays them out.
fs::path make_replica(const fs::path& parent) {
  const fs::path scene = parent / "room0";
  test::write_text(parent / "cam_params.json",
                   R"({"camera": {"w": 32, "h": 24, "fx": 20.0, "fy": 21.0, "cx": 15.5,)"
                   R"( "cy": 11.5, "scale": 6553.5}})");
  std::string traj;
  for (int i = 0; i < kFrames; ++i) {
    fs::create_directories(scene / "results");
    EXPECT_TRUE(cv::imwrite((scene / "results" / frame_file("frame", i, ".jpg")).string(),
                            cv::Mat(test::kHeight, test::kWidth, CV_8UC3, test::frame_bgr(i))));
    const cv::Mat depth(test::kHeight, test::kWidth, CV_16UC1,
                        cv::Scalar(test::frame_depth_m(i) * kReplicaScale));
    EXPECT_TRUE(cv::imwrite((scene / "results" / frame_file("depth", i, ".png")).string(), depth));
    const Eigen::Matrix4d T = pose(i).matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) traj += std::to_string(T(r, c)) + (r == 3 && c == 3 ? "\n" : " ");
    }
  }
  test::write_text(scene / "traj.txt", traj);
  return scene;
}

TEST(ReplicaSource, LoadsIntrinsicsDepthScaleAndPoses) {
  TempDir dir;
  const fs::path scene = make_replica(dir.path());
  auto src = ReplicaSource::open({.path = scene});
  ASSERT_TRUE(src) << src.error().to_string();
  const SourceInfo& info = (*src)->info();
  EXPECT_EQ(info.num_frames, kFrames);
  EXPECT_TRUE(info.has_ground_truth);
  EXPECT_DOUBLE_EQ(info.camera.fx, 20.0);
  EXPECT_DOUBLE_EQ(info.camera.fy, 21.0);
  EXPECT_DOUBLE_EQ(info.camera.cx, 15.5);
  EXPECT_EQ(info.camera.width, 32);
  EXPECT_EQ(info.camera.height, 24);
  RgbdFrame frame;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ((*src)->next(frame).status, ReadStatus::kFrame) << i;
    EXPECT_EQ(frame.index, i);
    EXPECT_DOUBLE_EQ(frame.t_s, i / 30.0);
    EXPECT_FALSE(validate_frame(frame).has_value());
    // Depth raw = round(d * 6553.5), so read back within half a unit.
    EXPECT_NEAR(frame.depth_m.at<float>(2, 3), test::frame_depth_m(i), 0.5 / kReplicaScale + 1e-6);
    EXPECT_NEAR(frame.rgb.at<cv::Vec3b>(2, 3)[0], 200 - i, 2);  // R first
    ASSERT_TRUE(frame.T_w_c_gt);
    EXPECT_LT((frame.T_w_c_gt->inverse() * pose(i)).log().norm(), 1e-5);
  }
  EXPECT_EQ((*src)->next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ((*src)->stats().frames_delivered, kFrames);
}

TEST(ReplicaSource, SkipsABadFrameAndGoesOn) {
  TempDir dir;
  const fs::path scene = make_replica(dir.path());
  fs::remove(scene / "results" / frame_file("frame", 1, ".jpg"));
  test::truncate_file(scene / "results" / frame_file("depth", 2, ".png"));
  auto src = ReplicaSource::open({.path = scene, .rate_hz = 10.0});
  ASSERT_TRUE(src);
  RgbdFrame frame;
  ASSERT_EQ((*src)->next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ((*src)->next(frame).error->code, ErrorCode::kMissingFile);
  EXPECT_EQ((*src)->next(frame).error->code, ErrorCode::kCorruptImage);
  EXPECT_EQ((*src)->next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ((*src)->stats().frames_skipped, 2);
  EXPECT_EQ((*src)->stats().skipped(ErrorCode::kMissingFile), 1);
}

TEST(ReplicaSource, FailsClearlyOnBadScenes) {
  TempDir dir;
  const fs::path scene = make_replica(dir.path());
  test::write_text(scene / "cam_params.json", R"({"camera": {"w": 32}})");  // shadows the parent's
  auto bad_params = ReplicaSource::open({.path = scene});
  ASSERT_FALSE(bad_params);
  EXPECT_EQ(bad_params.error().code, ErrorCode::kParseError);
  EXPECT_NE(bad_params.error().detail.find("camera.h"), std::string::npos);
  fs::remove(scene / "cam_params.json");

  test::write_text(scene / "traj.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n");  // 15 numbers
  auto bad_traj = ReplicaSource::open({.path = scene});
  ASSERT_FALSE(bad_traj);
  EXPECT_NE(bad_traj.error().detail.find("line 1"), std::string::npos);

  fs::remove(dir.path() / "cam_params.json");
  auto no_params = ReplicaSource::open({.path = scene});
  ASSERT_FALSE(no_params);
  EXPECT_EQ(no_params.error().code, ErrorCode::kMissingFile);
  EXPECT_FALSE(ReplicaSource::open({.path = scene, .rate_hz = 0.0}));
}

}  // namespace
}  // namespace splatmap
