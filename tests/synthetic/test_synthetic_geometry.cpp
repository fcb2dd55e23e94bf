// The rendered images against geometric oracles: a reference ray caster, hand-computed views,
// multi-view consistency with the ground-truth poses, and texture gradient.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "synthetic_test_util.hpp"

namespace splatmap {
namespace {

constexpr int kStride = 4;  // pixel subsampling of the slower checks

// Camera at (0, -2, 1.2) looking along +y (world z up): optical y = -z_w, x = +x_w. Off the room's
// mid-height, so that a vertically flipped image would not look the same.
SE3 looking_at_far_wall() {
  Eigen::Matrix3d R_w_c;
  R_w_c << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return SE3(R_w_c, Eigen::Vector3d(0.0, -2.0, 1.2));
}

TEST(SyntheticGeometry, DepthMatchesReferenceRayCaster) {
  SyntheticConfig config;
  config.moving_object = true;
  SyntheticSource source(config);
  RgbdFrame f;
  for (double t_s : {0.0, 2.7, 5.0, 8.1}) {
    const SE3 T_w_c = SyntheticSource::pose_at(t_s);
    source.render(T_w_c, t_s, f);
    const Eigen::Vector3d person_w = source.person_center_at(t_s);
    int checked = 0, agree = 0;
    for (int v = 0; v < f.height(); v += kStride) {
      for (int u = 0; u < f.width(); u += kStride) {
        const double z_ref =
            test::reference_depth(source.scene(), f.camera, T_w_c, u, v, &person_w);
        ++checked;
        if (std::abs(f.depth_m.at<float>(v, u) - z_ref) < 1e-4 * z_ref) ++agree;
      }
    }
    // Only rays grazing a box edge may round differently in float.
    EXPECT_GT(agree, 0.998 * checked) << "t_s " << t_s;
  }
}

TEST(SyntheticGeometry, HandComputedViewOfTheFarWall) {
  SyntheticSource source(SyntheticConfig{});
  RgbdFrame f;
  source.render(looking_at_far_wall(), 0.0, f);
  // The far wall y = 2.5 is 4.5 m ahead and fronto-parallel: depth (z, not ray length) is 4.5
  // wherever it is seen, including the image centre.
  EXPECT_NEAR(f.depth_m.at<float>(240, 320), 4.5, 1e-4);
  int on_wall = 0;
  for (int u = 0; u < f.width(); ++u) {
    if (std::abs(f.depth_m.at<float>(180, u) - 4.5) < 1e-4) ++on_wall;
  }
  EXPECT_GT(on_wall, f.width() / 2) << "row 180 sees mostly the far wall";
  // The image's top rows see the ceiling (z = 3) and its bottom-left corner the floor (z = 0):
  // optical y points down.
  for (int u = 0; u < f.width(); u += kStride) {
    EXPECT_NEAR(test::world_point(f, u, 0).z(), 3.0, 1e-3) << "u " << u;
  }
  EXPECT_NEAR(test::world_point(f, 5, f.height() - 1).z(), 0.0, 1e-3);
}

TEST(SyntheticGeometry, PersonAppearsWhereItsCentreProjects) {
  SyntheticConfig config;
  config.moving_object = true;
  SyntheticSource source(config);
  RgbdFrame f;
  int seen = 0;
  for (double t_s = 0.0; t_s < 10.0; t_s += 0.25) {
    source.render(SyntheticSource::pose_at(t_s), t_s, f);
    const Eigen::Vector3d c_c = f.T_w_c_gt->inverse() * source.person_center_at(t_s);
    if (c_c.z() <= 0.5) continue;
    const Eigen::Vector2d uv = f.camera.project(c_c);
    if (uv.x() < 20 || uv.y() < 20 || uv.x() > f.width() - 21 || uv.y() > f.height() - 21) continue;
    ++seen;
    // The box is convex, so its centre projects inside its silhouette (unless occluded).
    const cv::Rect box = cv::boundingRect(f.mask);
    EXPECT_TRUE(box.contains(cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y()))))
        << "t_s " << t_s << " centre " << uv.transpose() << " mask box " << box;
  }
  EXPECT_GE(seen, 4) << "the person crosses the view";
}

TEST(SyntheticGeometry, GroundTruthPosesReprojectDepthAndColour) {
  SyntheticConfig config;
  config.num_frames = 31;
  SyntheticSource source(config);
  const auto frames = test::read_frames(source, config.num_frames);
  for (const auto& [i, j] : {std::pair{0, 5}, std::pair{10, 20}, std::pair{15, 30}}) {
    const RgbdFrame &a = frames[static_cast<size_t>(i)], &b = frames[static_cast<size_t>(j)];
    const SE3 T_b_a = b.T_w_c_gt->inverse() * *a.T_w_c_gt;
    const cv::Mat grey_a = test::grey(a.rgb), grey_b = test::grey(b.rgb);
    int compared = 0, depth_ok = 0;
    std::vector<double> colour_err;
    for (int v = 0; v < a.height(); v += kStride) {
      for (int u = 0; u < a.width(); u += kStride) {
        const Eigen::Vector3d p_b = T_b_a * a.camera.backproject(u, v, a.depth_m.at<float>(v, u));
        const Eigen::Vector2d uv = b.camera.project(p_b);
        if (p_b.z() <= 0 || uv.x() < 0 || uv.y() < 0 || uv.x() > b.width() - 1 ||
            uv.y() > b.height() - 1) {
          continue;
        }
        ++compared;
        if (std::abs(test::bilinear(b.depth_m, uv.x(), uv.y()) - p_b.z()) > 0.01) continue;
        ++depth_ok;
        colour_err.push_back(
            std::abs(test::bilinear(grey_b, uv.x(), uv.y()) - grey_a.at<float>(v, u)));
      }
    }
    ASSERT_GT(compared, 5000) << i << "->" << j;
    // Misses are disocclusions and depth edges only.
    EXPECT_GT(depth_ok, 0.95 * compared) << i << "->" << j;
    // Brightness constancy (view-independent shading), up to 8-bit rounding and resampling.
    EXPECT_LT(test::median(colour_err), 1.0) << i << "->" << j;
    std::sort(colour_err.begin(), colour_err.end());
    EXPECT_LT(colour_err[colour_err.size() * 9 / 10], 3.0) << i << "->" << j;
  }
}

TEST(SyntheticGeometry, TexturesHaveGradientEverywhere) {
  constexpr int kBlockPx = 32;
  constexpr double kMinMedianGradient = 1.0;  // grey levels per pixel
  SyntheticSource source(SyntheticConfig{});
  RgbdFrame f;
  for (double t_s : {0.0, 3.3, 6.6, 9.9}) {
    source.render(SyntheticSource::pose_at(t_s), t_s, f);
    const cv::Mat g = test::grey(f.rgb);
    int blocks = 0, textured = 0;
    for (int v0 = 0; v0 + kBlockPx <= g.rows; v0 += kBlockPx) {
      for (int u0 = 0; u0 + kBlockPx <= g.cols; u0 += kBlockPx) {
        std::vector<double> mag;
        for (int v = std::max(v0, 1); v < std::min(v0 + kBlockPx, g.rows - 1); ++v) {
          for (int u = std::max(u0, 1); u < std::min(u0 + kBlockPx, g.cols - 1); ++u) {
            const double gx = 0.5 * (g.at<float>(v, u + 1) - g.at<float>(v, u - 1));
            const double gy = 0.5 * (g.at<float>(v + 1, u) - g.at<float>(v - 1, u));
            mag.push_back(std::hypot(gx, gy));
          }
        }
        ++blocks;
        if (test::median(mag) > kMinMedianGradient) ++textured;
      }
    }
    EXPECT_GT(textured, 0.9 * blocks) << "t_s " << t_s << ": " << textured << "/" << blocks;
  }
}

}  // namespace
}  // namespace splatmap
