// Holes without observed depth are seeded at a guessed depth, flagged, and kept through
// compaction.

#include <gtest/gtest.h>

#include "tests/mapping/mapping_fixtures.hpp"

namespace splatmap {
namespace {

using namespace splatmap::test;

/// Keyframe with its depth cleared in the rectangle [x0, x1) x [y0, y1).
Keyframe keyframe_with_depth_hole(int x0, int x1, int y0, int y1) {
  Keyframe kf = trajectory_keyframe(0, 0.0);
  kf.frame.depth_m(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(0.0f);
  return kf;
}

double hole_coverage(const GaussianMap& map, const Keyframe& kf, const cv::Rect& hole) {
  raster::Rasterizer raster(test_raster_config());
  const raster::RenderOutput& r = render_at(raster, map, kf.frame, kf.T_w_c);
  int opaque = 0;
  for (int y = hole.y; y < hole.y + hole.height; ++y) {
    for (int x = hole.x; x < hole.x + hole.width; ++x) {
      opaque += r.alpha[static_cast<size_t>(y) * r.width + x] >= 0.5f;
    }
  }
  return static_cast<double>(opaque) / hole.area();
}

TEST(MissingDepth, HolesWithoutDepthAreSeededAndFlagged) {
  const cv::Rect hole(40, 30, 30, 40);
  const Keyframe kf =
      keyframe_with_depth_hole(hole.x, hole.x + hole.width, hole.y, hole.y + hole.height);
  MapperConfig off = test_mapper_config(0);
  off.seed_missing_depth = false;
  Mapper without(off, test_raster_config());
  without.add_keyframe(kf);
  EXPECT_LT(hole_coverage(without.map(), kf, hole), 0.2);
  EXPECT_EQ(std::count(without.map().stats().depth_guessed.begin(),
                       without.map().stats().depth_guessed.end(), uint8_t{1}),
            0);

  Mapper with(test_mapper_config(0), test_raster_config());
  with.add_keyframe(kf);
  EXPECT_GT(hole_coverage(with.map(), kf, hole), 0.95);
  const auto& guessed = with.map().stats().depth_guessed;
  const int64_t n_guessed = std::count(guessed.begin(), guessed.end(), uint8_t{1});
  // One seed per 2x2 grid cell of the hole (pixel stride 2).
  EXPECT_NEAR(static_cast<double>(n_guessed), hole.area() / 4.0, hole.area() / 16.0);
  // Every flagged Gaussian projects into the hole.
  const SE3 T_c_w = kf.T_w_c.inverse();
  for (size_t i = 0; i < guessed.size(); ++i) {
    if (guessed[i] == 0) continue;
    const auto m = with.map().means();
    const Eigen::Vector3d p_c = T_c_w * Eigen::Vector3d(m[3 * i], m[3 * i + 1], m[3 * i + 2]);
    const Eigen::Vector2d uv = kf.frame.camera.project(p_c);
    EXPECT_TRUE(hole.contains(
        cv::Point(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())))))
        << uv.transpose();
  }
  // Compaction keeps the flags with their Gaussians.
  std::vector<uint8_t> keep(guessed.size(), 1);
  for (size_t i = 0; i < keep.size(); i += 2) keep[i] = 0;
  std::vector<uint8_t> expected;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (keep[i] != 0) expected.push_back(guessed[i]);
  }
  with.compact(keep);
  EXPECT_EQ(with.map().stats().depth_guessed, expected);
  EXPECT_FALSE(with.map().validate());
}

}  // namespace
}  // namespace splatmap
