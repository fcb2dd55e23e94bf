#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "drivers/file_read.hpp"
#include "service/daemon/snapshot_store.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

class SnapshotStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    state_ = fs::temp_directory_path() /
             ("splatmap_test_snapshots_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(state_);
  }
  void TearDown() override { fs::remove_all(state_); }

  fs::path snapshots() const { return state_ / "snapshots"; }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(snapshots())) {
      names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }
  std::string latest() const {
    Result<std::string> text = read_file_text(snapshots() / "latest");
    return text ? *text : "(none)";
  }

  fs::path state_;
};

/// A map whose floats have awkward values in every array (exactness check), SH degree 1.
GaussianMap make_map(size_t n, float offset) {
  GaussianMap map(1);
  for (size_t i = 0; i < n; ++i) {
    const float f = offset + static_cast<float>(i) / 7.0f;
    GaussianParams p;
    p.mean = {f, -f * 0.3f, 1.0f + f / 11.0f};
    p.log_scale = {-3.1f - f / 13.0f, -2.7f, -4.0f + f / 3.0f};
    p.quat = Eigen::Vector4f(0.9f, 0.1f * f, -0.2f, 0.3f).normalized();
    p.opacity_logit = 0.123456789f * f - 1.0f;
    p.sh_dc = {f / 9.0f, -f / 17.0f, 0.333333f};
    p.sh_rest.resize(map.sh_rest_stride());
    for (size_t k = 0; k < p.sh_rest.size(); ++k) p.sh_rest[k] = f / static_cast<float>(k + 3);
    map.push_back(p);
  }
  return map;
}

Trajectory make_trajectory(int n) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0.2, 1.0, -0.3).normalized()));
    t.push_back({1305031102.175304 + i / 30.0, SE3(q, {0.01 * i, -0.5, 1.0 + 0.002 * i})});
  }
  return t;
}

SnapshotManifest make_manifest(int64_t frame_index) {
  SnapshotManifest m;
  m.map_version = 7;
  m.frame_index = frame_index;
  m.t_s = 1305031102.175304 + frame_index / 30.0;
  m.last_T_w_c = SE3(Eigen::Quaterniond(0.8, 0.2, -0.4, 0.1), {0.25, -1.5, 3.0});
  m.source = "tum:/data/rgbd_dataset_freiburg1_desk";
  return m;
}

void expect_same_floats(std::span<const float> a, std::span<const float> b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

TEST_F(SnapshotStoreTest, WriteAndLoadRoundTrip) {
  SnapshotStore store(state_, 3);
  const GaussianMap map = make_map(50, 0.5f);
  const Trajectory trajectory = make_trajectory(12);
  const SnapshotManifest manifest = make_manifest(11);
  Result<fs::path> written = store.write(map, trajectory, manifest);
  ASSERT_TRUE(written.ok()) << written.error().to_string();
  EXPECT_EQ(*written, snapshots() / "snap-000001");
  EXPECT_EQ(entries(), (std::vector<std::string>{"latest", "snap-000001"}));
  EXPECT_EQ(latest(), "snap-000001\n");
  for (const char* file : {"map.ply", "trajectory.txt", "manifest.json"}) {
    EXPECT_TRUE(fs::is_regular_file(*written / file)) << file;
  }

  Result<LoadedSnapshot> loaded = store.load_latest();
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_EQ(loaded->dir, *written);
  const SnapshotManifest& m = loaded->manifest;
  EXPECT_EQ(m.sequence, 1);
  EXPECT_EQ(m.map_version, 7);
  EXPECT_EQ(m.frame_index, 11);
  EXPECT_EQ(m.t_s, manifest.t_s);
  EXPECT_EQ(m.map_size, 50);
  EXPECT_EQ(m.source, manifest.source);
  EXPECT_TRUE(std::regex_match(m.created_utc, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << m.created_utc;
  EXPECT_TRUE(m.last_T_w_c.translation() == manifest.last_T_w_c.translation());
  EXPECT_LT(m.last_T_w_c.rotation().angularDistance(manifest.last_T_w_c.rotation()), 1e-12);

  const GaussianMap& back = loaded->map;
  EXPECT_EQ(back.sh_degree(), 1);
  expect_same_floats(map.means(), back.means(), "means");
  expect_same_floats(map.log_scales(), back.log_scales(), "log_scales");
  expect_same_floats(map.quats(), back.quats(), "quats");
  expect_same_floats(map.opacity_logits(), back.opacity_logits(), "opacity_logits");
  expect_same_floats(map.sh_dc(), back.sh_dc(), "sh_dc");
  expect_same_floats(map.sh_rest(), back.sh_rest(), "sh_rest");

  ASSERT_EQ(loaded->trajectory.size(), trajectory.size());
  for (size_t i = 0; i < trajectory.size(); ++i) {
    EXPECT_NEAR(loaded->trajectory[i].t_s, trajectory[i].t_s, 1e-6);
    EXPECT_LT(
        (loaded->trajectory[i].T_w_c.translation() - trajectory[i].T_w_c.translation()).norm(),
        1e-8);
    EXPECT_LT(
        loaded->trajectory[i].T_w_c.rotation().angularDistance(trajectory[i].T_w_c.rotation()),
        1e-8);
  }

  // The manifest's layout: the pose as translation + quaternion.
  const nlohmann::json j = nlohmann::json::parse(*read_file_text(*written / "manifest.json"));
  EXPECT_EQ(j.at("last_T_w_c").at("t_xyz"), nlohmann::json({0.25, -1.5, 3.0}));
  EXPECT_EQ(j.at("last_T_w_c").at("q_xyzw").size(), 4u);
  EXPECT_EQ(j.at("files").at("map"), "map.ply");
}

TEST_F(SnapshotStoreTest, KeepsTheNewestN) {
  SnapshotStore store(state_, 2);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(store.write(make_map(5 + i, 0.0f), make_trajectory(i + 1), make_manifest(i)).ok());
  }
  EXPECT_EQ(entries(), (std::vector<std::string>{"latest", "snap-000003", "snap-000004"}));
  EXPECT_EQ(latest(), "snap-000004\n");
  Result<LoadedSnapshot> loaded = store.load_latest();
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_EQ(loaded->manifest.sequence, 4);
  EXPECT_EQ(loaded->map.size(), 8u);
  EXPECT_EQ(loaded->manifest.frame_index, 3);
}

TEST_F(SnapshotStoreTest, SequenceContinuesAfterReopen) {
  {
    SnapshotStore store(state_, 1);
    ASSERT_TRUE(store.write(make_map(3, 0.0f), {}, make_manifest(0)).ok());
    ASSERT_TRUE(store.write(make_map(3, 0.0f), {}, make_manifest(1)).ok());
  }
  SnapshotStore reopened(state_, 1);  // a restart of the daemon
  Result<fs::path> third = reopened.write(make_map(3, 0.0f), {}, make_manifest(2));
  ASSERT_TRUE(third.ok()) << third.error().to_string();
  EXPECT_EQ(third->filename(), "snap-000003");
  EXPECT_EQ(entries(), (std::vector<std::string>{"latest", "snap-000003"}));
  Result<LoadedSnapshot> loaded = reopened.load_latest();
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_EQ(loaded->manifest.sequence, 3);
  EXPECT_TRUE(loaded->trajectory.empty());
}

TEST_F(SnapshotStoreTest, LeftoversOfACrashAreNeverLoadedAndRemovedOnTheNextWrite) {
  SnapshotStore store(state_, 3);
  ASSERT_TRUE(store.write(make_map(4, 0.0f), make_trajectory(2), make_manifest(1)).ok());
  // A crash while writing snapshot 2: its folder is still "*.tmp", with complete-looking files.
  fs::copy(snapshots() / "snap-000001", snapshots() / "snap-000002.tmp");
  std::ofstream(snapshots() / "latest.tmp.12345") << "snap-000002\n";
  Result<LoadedSnapshot> loaded = store.load_latest();
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_EQ(loaded->dir, snapshots() / "snap-000001");
  fs::remove(snapshots() / "latest");  // even without "latest", a .tmp folder is not a snapshot
  loaded = store.load_latest();
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_EQ(loaded->dir, snapshots() / "snap-000001");

  ASSERT_TRUE(store.write(make_map(6, 0.0f), make_trajectory(3), make_manifest(2)).ok());
  EXPECT_EQ(entries(), (std::vector<std::string>{"latest", "snap-000001", "snap-000002"}));
  loaded = store.load_latest();
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_EQ(loaded->map.size(), 6u);
}

TEST_F(SnapshotStoreTest, BadLatestFallsBackToTheNewestCompleteSnapshot) {
  SnapshotStore store(state_, 5);
  ASSERT_TRUE(store.write(make_map(4, 0.0f), make_trajectory(2), make_manifest(1)).ok());
  ASSERT_TRUE(store.write(make_map(5, 0.0f), make_trajectory(3), make_manifest(2)).ok());
  ASSERT_TRUE(store.write(make_map(6, 0.0f), make_trajectory(4), make_manifest(3)).ok());
  auto newest_sequence = [&] {
    Result<LoadedSnapshot> loaded = store.load_latest();
    EXPECT_TRUE(loaded.ok()) << loaded.error().to_string();
    return loaded ? loaded->manifest.sequence : -1;
  };
  std::ofstream(snapshots() / "latest") << "snap-000042\n";  // names a missing folder
  EXPECT_EQ(newest_sequence(), 3);
  std::ofstream(snapshots() / "latest") << "\x01\x02 garbage";
  EXPECT_EQ(newest_sequence(), 3);
  std::ofstream(snapshots() / "latest") << "snap-000001\n";  // an older complete one: used
  EXPECT_EQ(newest_sequence(), 1);
  std::ofstream(snapshots() / "latest") << "snap-000003\n";
  // The newest folder is damaged: a truncated map, then a missing manifest.
  fs::resize_file(snapshots() / "snap-000003" / "map.ply", 100);
  EXPECT_EQ(newest_sequence(), 2);
  fs::remove(snapshots() / "snap-000002" / "manifest.json");
  EXPECT_EQ(newest_sequence(), 1);
  std::ofstream(snapshots() / "snap-000001" / "manifest.json") << "{\"format\": 3";
  Result<LoadedSnapshot> none = store.load_latest();
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::kMissingFile);
}

TEST_F(SnapshotStoreTest, NothingToLoadIsMissingFile) {
  SnapshotStore store(state_, 3);
  Result<LoadedSnapshot> r = store.load_latest();  // no state dir at all
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kMissingFile);
  fs::create_directories(snapshots());
  r = store.load_latest();  // an empty snapshots dir
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kMissingFile);
  EXPECT_NE(r.error().detail.find(snapshots().string()), std::string::npos) << r.error().detail;
}

TEST_F(SnapshotStoreTest, AnInvalidMapIsNotWritten) {
  SnapshotStore store(state_, 3);
  GaussianMap map = make_map(3, 0.0f);
  map.means()[4] = std::numeric_limits<float>::quiet_NaN();
  Result<fs::path> r = store.write(map, {}, make_manifest(0));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(snapshots() / "snap-000001"));
  EXPECT_FALSE(fs::exists(snapshots() / "latest"));
}

TEST_F(SnapshotStoreTest, AnUnwritableStateDirIsAnIoError) {
  fs::create_directories(state_);
  std::ofstream(snapshots()) << "a file where the folder should be";
  SnapshotStore store(state_, 3);
  Result<fs::path> r = store.write(make_map(3, 0.0f), {}, make_manifest(0));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIoError);
  EXPECT_NE(r.error().detail.find(snapshots().string()), std::string::npos) << r.error().detail;
}

TEST(SnapshotConfig, ValidateNamesTheField) {
  EXPECT_FALSE(SnapshotConfig{}.validate());
  SnapshotConfig c;
  c.keep = 0;
  ASSERT_TRUE(c.validate());
  EXPECT_EQ(c.validate()->detail, "snapshots.keep must be >= 1, got 0");
  c = SnapshotConfig{};
  c.period_s = 0.0;  // only on shutdown
  EXPECT_FALSE(c.validate());
  c.state_dir.clear();
  ASSERT_TRUE(c.validate());
  EXPECT_EQ(c.validate()->detail, "snapshots.state_dir must not be empty");
}

}  // namespace
}  // namespace splatmap
