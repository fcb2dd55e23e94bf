// DdsBus maps over a real Cyclone DDS participant (loopback only): the chunked snapshot reaches
// a late-joining reader exactly, a smaller new version disposes the stale chunks, and the
// latched PointCloud2 has the layout rviz expects.

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cstring>
#include <set>
#include <thread>
#include <vector>

#include "service/bus/dds_bus.hpp"
#include "service/bus/dds_convert.hpp"
#include "tests/bus/dds_bus_fixtures.hpp"

namespace splatmap {
namespace {

constexpr uint32_t kDomain = 18;  // topics are also made unique per process (isolated_config)
constexpr double kTimeoutS = 20.0;

struct Participant {
  explicit Participant(uint32_t domain) : id(dds_create_participant(domain, nullptr, nullptr)) {}
  ~Participant() {
    if (id > 0) dds_delete(id);
  }
  dds_entity_t id;
};

bus::MapMessage map_message(int64_t version, double t_s, GaussianMap map) {
  return {version, t_s, std::make_shared<const GaussianMap>(std::move(map))};
}

// What a snapshot reader received until it assembled a version (or timed out).
struct Received {
  std::vector<bus::AssembledMap> maps;  // in the order they completed
  std::set<int64_t> versions;           // of every chunk with data
  std::set<uint32_t> chunk_indices;     // of every chunk with data
  int invalid = 0;                      // samples without data (disposals, unregistrations)
};

// Takes snapshot chunks until `want_maps` versions were assembled.
Received receive_snapshots(dds_entity_t reader, size_t want_maps) {
  Received r;
  bus::MapAssembler assembler;
  auto on_chunk = [&](const splatmap_msg_MapSnapshotChunk& c) {
    r.versions.insert(c.version);
    r.chunk_indices.insert(c.chunk_index);
    auto got = assembler.add(c);
    ASSERT_TRUE(got) << got.error().to_string();
    if (*got) r.maps.push_back(std::move(**got));
  };
  test::take_until<splatmap_msg_MapSnapshotChunk>(
      reader, kTimeoutS, on_chunk, [&] { return r.maps.size() >= want_maps; }, &r.invalid);
  // Anything else already delivered (historical data arrives when the reader is created).
  test::take_until<splatmap_msg_MapSnapshotChunk>(
      reader, 0.0, on_chunk, [] { return true; }, &r.invalid);
  return r;
}

struct SnapshotCase {
  size_t gaussians;
  int sh_degree;
  int chunk_gaussians;
};

class DdsBusSnapshot : public ::testing::TestWithParam<SnapshotCase> {};

TEST_P(DdsBusSnapshot, LateJoinerAssemblesTheMapExactly) {
  const SnapshotCase c = GetParam();
  bus::DdsConfig config = test::isolated_config(kDomain);
  config.map_frame = "world";
  config.snapshot_chunk_gaussians = c.chunk_gaussians;
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  const GaussianMap map = test::random_map(c.gaussians, c.sh_degree, 7);
  ASSERT_EQ((*bus)->publish_map(map_message(3, 17.25, map)), std::nullopt);

  Participant client(kDomain);  // joins after the publication
  const dds_entity_t reader = test::create_reader(client.id, &splatmap_msg_MapSnapshotChunk_desc,
                                                  config.snapshot_topic, true, 1);
  ASSERT_GT(reader, 0);
  const Received r = receive_snapshots(reader, 1);
  ASSERT_EQ(r.maps.size(), 1u);
  EXPECT_EQ(r.maps[0].version, 3);
  EXPECT_EQ(r.maps[0].t_s, 17.25);
  EXPECT_EQ(r.maps[0].frame_id, "world");
  test::expect_maps_equal(r.maps[0].map, map);
  const uint32_t chunks =
      bus::snapshot_chunk_count(c.gaussians, static_cast<uint32_t>(c.chunk_gaussians));
  EXPECT_GT(chunks, 1u);
  EXPECT_EQ(r.chunk_indices.size(), chunks);
}

INSTANTIATE_TEST_SUITE_P(Maps, DdsBusSnapshot,
                         ::testing::Values(SnapshotCase{50000, 0, 16384},
                                           SnapshotCase{700, 1, 256}));

TEST(DdsBus, SmallerVersionDisposesStaleChunks) {
  const bus::DdsConfig config = test::isolated_config(kDomain);  // 16384 Gaussians per chunk
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  Participant client(kDomain);
  const dds_entity_t live = test::create_reader(client.id, &splatmap_msg_MapSnapshotChunk_desc,
                                                config.snapshot_topic, true, 1);
  ASSERT_GT(live, 0);
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.snapshot_topic, 1, kTimeoutS));

  const GaussianMap big = test::random_map(50000, 0, 1);    // 4 chunks
  const GaussianMap small = test::random_map(20000, 0, 2);  // 2 chunks
  // The live reader keeps the last sample per chunk: it takes version 1 before version 2.
  ASSERT_EQ((*bus)->publish_map(map_message(1, 1.0, big)), std::nullopt);
  const Received live_first = receive_snapshots(live, 1);
  ASSERT_EQ(live_first.maps.size(), 1u);
  EXPECT_EQ(live_first.maps[0].version, 1);
  ASSERT_EQ((*bus)->publish_map(map_message(2, 2.0, small)), std::nullopt);
  const Received live_second = receive_snapshots(live, 1);
  ASSERT_EQ(live_second.maps.size(), 1u);
  EXPECT_EQ(live_second.maps[0].version, 2);
  test::expect_maps_equal(live_second.maps[0].map, small);
  EXPECT_GE(live_second.invalid, 2);  // chunks 2 and 3 disposed

  const dds_entity_t late = test::create_reader(client.id, &splatmap_msg_MapSnapshotChunk_desc,
                                                config.snapshot_topic, true, 1);
  ASSERT_GT(late, 0);
  const Received seen_late = receive_snapshots(late, 1);
  ASSERT_EQ(seen_late.maps.size(), 1u);
  EXPECT_EQ(seen_late.maps[0].version, 2);
  test::expect_maps_equal(seen_late.maps[0].map, small);
  EXPECT_EQ(seen_late.versions, (std::set<int64_t>{2}));
  EXPECT_EQ(seen_late.chunk_indices, (std::set<uint32_t>{0, 1}));
}

TEST(DdsBus, PoseAndMapThreadsPublishConcurrently) {
  const bus::DdsConfig config = test::isolated_config(kDomain);
  Participant client(kDomain);
  const dds_entity_t poses = test::create_reader(
      client.id, &geometry_msgs_msg_dds__PoseStamped__desc, config.pose_topic, false, 0);
  ASSERT_GT(poses, 0);
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.pose_topic, 1, kTimeoutS));

  constexpr int kPoses = 300;
  constexpr int kMaps = 6;
  std::atomic<int> failures{0};
  std::thread pose_thread([&] {
    for (int i = 0; i < kPoses; ++i) {
      if ((*bus)->publish_pose({i, 0.01 * i, SE3(), TrackingState::kTracking})) ++failures;
      if ((*bus)->publish_status({})) ++failures;
    }
  });
  std::vector<GaussianMap> maps;
  for (int v = 1; v <= kMaps; ++v) maps.push_back(test::random_map(9000 * v, 0, v));
  for (int v = 1; v <= kMaps; ++v) {  // sizes grow and shrink: chunks written and disposed
    const GaussianMap& m = maps[v % 2 == 0 ? v - 1 : kMaps - v];
    if ((*bus)->publish_map(map_message(v, v, m))) ++failures;
  }
  pose_thread.join();
  EXPECT_EQ(failures.load(), 0);

  int got = 0;
  EXPECT_TRUE(test::take_until<geometry_msgs_msg_dds__PoseStamped_>(
      poses, kTimeoutS, [&](const geometry_msgs_msg_dds__PoseStamped_&) { ++got; },
      [&] { return got == kPoses; }));
  const dds_entity_t late = test::create_reader(client.id, &splatmap_msg_MapSnapshotChunk_desc,
                                                config.snapshot_topic, true, 1);
  const Received r = receive_snapshots(late, 1);
  ASSERT_EQ(r.maps.size(), 1u);
  EXPECT_EQ(r.maps[0].version, kMaps);
  test::expect_maps_equal(r.maps[0].map, maps[kMaps - 1]);
  EXPECT_EQ(r.versions, (std::set<int64_t>{kMaps}));
}

float packed(uint8_t r, uint8_t g, uint8_t b) {
  return std::bit_cast<float>((uint32_t{r} << 16) | (uint32_t{g} << 8) | uint32_t{b});
}

TEST(DdsBus, MapPointsCloudHasRvizLayout) {
  const bus::DdsConfig config = test::isolated_config(kDomain);
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  GaussianMap map = test::random_map(1000, 0, 3);
  // Colours with known bytes: rgb 1 -> 255, 0 -> 0, 0.5 -> 128 (rounded), beyond 0..1 clamped.
  const float dc[2][3] = {{rgb_to_sh_dc(1.0f), rgb_to_sh_dc(0.0f), rgb_to_sh_dc(0.5f)},
                          {rgb_to_sh_dc(1.7f), rgb_to_sh_dc(-0.4f), rgb_to_sh_dc(0.2f)}};
  std::memcpy(map.sh_dc().data(), dc, sizeof(dc));
  ASSERT_EQ((*bus)->publish_map(map_message(1, 5.5, map)), std::nullopt);

  Participant client(kDomain);
  const dds_entity_t reader = test::create_reader(
      client.id, &sensor_msgs_msg_dds__PointCloud2__desc, config.map_points_topic, true, 1);
  ASSERT_GT(reader, 0);
  int clouds = 0;
  ASSERT_TRUE(test::take_until<sensor_msgs_msg_dds__PointCloud2_>(
      reader, kTimeoutS,
      [&](const sensor_msgs_msg_dds__PointCloud2_& m) {
        ++clouds;
        EXPECT_STREQ(m.header.frame_id, "map");
        EXPECT_EQ(m.header.stamp.sec, 5);
        EXPECT_EQ(m.header.stamp.nanosec, 500000000u);
        EXPECT_EQ(m.height, 1u);
        EXPECT_EQ(m.width, 1000u);
        EXPECT_FALSE(m.is_bigendian);
        EXPECT_TRUE(m.is_dense);
        EXPECT_EQ(m.point_step, 16u);
        EXPECT_EQ(m.row_step, 16000u);
        ASSERT_EQ(m.fields._length, 4u);
        const char* names[4] = {"x", "y", "z", "rgb"};
        for (uint32_t f = 0; f < 4; ++f) {
          EXPECT_STREQ(m.fields._buffer[f].name, names[f]);
          EXPECT_EQ(m.fields._buffer[f].offset, 4 * f);
          EXPECT_EQ(m.fields._buffer[f].datatype, 7);  // FLOAT32
          EXPECT_EQ(m.fields._buffer[f].count, 1u);
        }
        ASSERT_EQ(m.data._length, 16000u);
        std::vector<float> points(4000);
        std::memcpy(points.data(), m.data._buffer, m.data._length);
        for (size_t i = 0; i < 1000; ++i) {
          for (size_t k = 0; k < 3; ++k) ASSERT_EQ(points[4 * i + k], map.means()[3 * i + k]);
        }
        EXPECT_EQ(std::bit_cast<uint32_t>(points[3]), std::bit_cast<uint32_t>(packed(255, 0, 128)));
        EXPECT_EQ(std::bit_cast<uint32_t>(points[7]), std::bit_cast<uint32_t>(packed(255, 0, 51)));
      },
      [&] { return clouds == 1; }));
}

}  // namespace
}  // namespace splatmap
