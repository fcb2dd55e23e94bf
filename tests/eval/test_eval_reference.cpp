// Reproduces evo's numbers on the shared TUM trajectories (shared/data/README.md). Median, min,
// std, count and the Sim(3) case were measured with evo 1.38.1:
// evo_ape tum GT EST -a[s] --t_max_diff 0.02.

#include <gtest/gtest.h>

#include "core/eval/ate.hpp"
#include "service/io/file_io.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap {
namespace {

constexpr char kDir[] = "evo_tum_trajectories";
constexpr double kTol_m = 1e-5;  // evo prints 6 decimals

Result<AteResult> ate_of(const std::string& gt, const std::string& est, AteConfig config = {}) {
  auto ref = read_tum_trajectory_file(test::data_path(std::string(kDir) + "/" + gt));
  auto traj = read_tum_trajectory_file(test::data_path(std::string(kDir) + "/" + est));
  if (!ref) return ref.error();
  if (!traj) return traj.error();
  return compute_ate(*ref, *traj, config);
}

TEST(EvoReference, Fr1XyzRgbdslam) {
  SKIP_WITHOUT_DATA(kDir);
  auto ate = ate_of("freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt");
  ASSERT_TRUE(ate) << ate.error().to_string();
  EXPECT_NEAR(ate->error_m.rmse, 0.013473, kTol_m);
  EXPECT_NEAR(ate->error_m.mean, 0.012029, kTol_m);
  EXPECT_NEAR(ate->error_m.max, 0.034727, kTol_m);
  EXPECT_NEAR(ate->error_m.median, 0.011176, kTol_m);
  EXPECT_NEAR(ate->error_m.min, 0.000939, kTol_m);
  EXPECT_NEAR(ate->error_m.std, 0.006068, kTol_m);
  EXPECT_EQ(ate->error_m.count, 786u);  // of 788 estimate poses
}

TEST(EvoReference, Fr2DeskOrb) {
  SKIP_WITHOUT_DATA(kDir);
  auto ate = ate_of("fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt");
  ASSERT_TRUE(ate) << ate.error().to_string();
  EXPECT_NEAR(ate->error_m.rmse, 0.008146, kTol_m);
  EXPECT_NEAR(ate->error_m.mean, 0.007517, kTol_m);
  EXPECT_NEAR(ate->error_m.max, 0.024338, kTol_m);
  EXPECT_EQ(ate->error_m.count, 2225u);
}

TEST(EvoReference, Fr1XyzOrbMonoSim3) {
  SKIP_WITHOUT_DATA(kDir);
  auto ate = ate_of("freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-ORB_kf_mono.txt",
                    AteConfig{.with_scale = true});
  ASSERT_TRUE(ate) << ate.error().to_string();
  EXPECT_NEAR(ate->error_m.rmse, 0.009755, kTol_m);
  EXPECT_NEAR(ate->error_m.max, 0.027924, kTol_m);
  EXPECT_EQ(ate->error_m.count, 32u);
}

}  // namespace
}  // namespace splatmap
