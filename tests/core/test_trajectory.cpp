#include <gtest/gtest.h>

#include "core/trajectory/trajectory.hpp"

namespace splatmap {
namespace {

TEST(TumTrajectory, ParseFormatRoundTrip) {
  const std::string text =
      "# comment\n\n1305031235.7030 1.2587 0.6505 1.4594 0.6945 0.6370 -0.2495 -0.2227\n"
      "1305031235.7131,1.2590,0.6506,1.4580,0.6960,0.6381,-0.2466,-0.2181\r\n";
  auto traj = parse_tum_trajectory(text);
  ASSERT_TRUE(traj) << traj.error().to_string();
  ASSERT_EQ(traj->size(), 2u);
  EXPECT_DOUBLE_EQ((*traj)[0].t_s, 1305031235.7030);
  EXPECT_DOUBLE_EQ((*traj)[1].T_w_c.translation().z(), 1.4580);
  auto again = parse_tum_trajectory(format_tum_trajectory(*traj));
  ASSERT_TRUE(again);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR((*again)[i].t_s, (*traj)[i].t_s, 1e-6);
    EXPECT_LT(((*again)[i].T_w_c.inverse() * (*traj)[i].T_w_c).log().norm(), 1e-8);
  }
}

TEST(TumTrajectory, MalformedLineNamesTheLine) {
  auto r = parse_tum_trajectory("# x\n1 2 3 4 5 6 7 8\n1 2 3 nan 5 6 7 8\n");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kParseError);
  EXPECT_NE(r.error().detail.find("line 3"), std::string::npos);
  EXPECT_FALSE(parse_tum_trajectory("1 2 3 4 5 6 7\n"));
  EXPECT_FALSE(parse_tum_trajectory("1 2 3 4 0 0 0 0\n"));  // zero quaternion
}

TEST(TumTrajectory, InterpolatesBetweenSamples) {
  Trajectory t{{0.0, SE3()}, {1.0, SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2, 0, 0))}};
  auto mid = interpolate_pose(t, 0.25, 2.0);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->translation().x(), 0.5, 1e-12);
  EXPECT_FALSE(interpolate_pose(t, 0.5, 0.5));  // gap too large
  EXPECT_FALSE(interpolate_pose(t, 1.5, 2.0));  // outside
  EXPECT_TRUE(interpolate_pose(t, 1.0, 2.0));   // exactly at the end
  EXPECT_TRUE(interpolate_pose(t, 1.01, 2.0, 0.02));
}

}  // namespace
}  // namespace splatmap
