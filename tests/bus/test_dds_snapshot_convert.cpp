// Snapshot chunking and assembly without a transport: chunk boundaries, any arrival order,
// interleaved versions, and malformed chunks.

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "service/bus/dds_convert.hpp"
#include "tests/bus/dds_bus_fixtures.hpp"

namespace splatmap {
namespace {

const std::string kFrame = "map";

std::vector<splatmap_msg_MapSnapshotChunk> chunks_of(const bus::MapMessage& m, uint32_t per) {
  std::vector<splatmap_msg_MapSnapshotChunk> out;
  const uint32_t n = bus::snapshot_chunk_count(m.map->size(), per);
  for (uint32_t i = 0; i < n; ++i) out.push_back(bus::to_snapshot_chunk(m, kFrame, per, i));
  return out;
}

bus::MapMessage message(int64_t version, size_t n, int sh_degree) {
  return {version, 4.0, std::make_shared<const GaussianMap>(test::random_map(n, sh_degree, 11))};
}

TEST(DdsSnapshotConvert, ChunkCountsAndBoundaries) {
  EXPECT_EQ(bus::snapshot_chunk_count(0, 100), 1u);
  EXPECT_EQ(bus::snapshot_chunk_count(1, 100), 1u);
  EXPECT_EQ(bus::snapshot_chunk_count(100, 100), 1u);
  EXPECT_EQ(bus::snapshot_chunk_count(101, 100), 2u);
  const bus::MapMessage m = message(5, 250, 2);
  const auto chunks = chunks_of(m, 100);
  ASSERT_EQ(chunks.size(), 3u);
  const uint32_t sizes[3] = {100, 100, 50};
  for (uint32_t i = 0; i < 3; ++i) {
    const auto& c = chunks[i];
    EXPECT_EQ(c.chunk_index, i);
    EXPECT_EQ(c.chunk_count, 3u);
    EXPECT_EQ(c.version, 5);
    EXPECT_EQ(c.total_gaussians, 250u);
    EXPECT_EQ(c.first_gaussian, 100 * i);
    EXPECT_EQ(c.sh_degree, 2);
    EXPECT_EQ(c.opacity_logits._length, sizes[i]);
    EXPECT_EQ(c.sh_rest._length, sizes[i] * 24);                      // 3 ((2 + 1)^2 - 1)
    EXPECT_EQ(c.quats._buffer, m.map->quats().data() + 4 * 100 * i);  // no copy
    EXPECT_STREQ(c.frame_id, "map");
  }
}

TEST(DdsSnapshotConvert, AssemblesInAnyOrder) {
  const bus::MapMessage m = message(2, 1000, 1);
  auto chunks = chunks_of(m, 64);
  std::reverse(chunks.begin(), chunks.end());
  std::swap(chunks[3], chunks[9]);
  bus::MapAssembler assembler;
  for (size_t i = 0; i < chunks.size(); ++i) {
    auto r = assembler.add(chunks[i]);
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(r->has_value(), i + 1 == chunks.size()) << "chunk " << i;
    if (i + 1 == chunks.size()) {
      EXPECT_EQ((*r)->version, 2);
      EXPECT_EQ((*r)->t_s, 4.0);
      EXPECT_EQ((*r)->frame_id, "map");
      test::expect_maps_equal((*r)->map, *m.map);
    }
  }
  EXPECT_EQ(assembler.pending_versions(), 0u);
}

TEST(DdsSnapshotConvert, NewerCompleteVersionDropsOlderPartialOnes) {
  const bus::MapMessage old_map = message(1, 300, 0);
  const bus::MapMessage new_map = message(2, 120, 0);
  const auto old_chunks = chunks_of(old_map, 100);
  const auto new_chunks = chunks_of(new_map, 100);
  bus::MapAssembler assembler;
  ASSERT_FALSE(*assembler.add(old_chunks[0]));
  ASSERT_FALSE(*assembler.add(new_chunks[1]));
  ASSERT_FALSE(*assembler.add(new_chunks[1]));  // a repeat changes nothing
  ASSERT_FALSE(*assembler.add(old_chunks[2]));
  EXPECT_EQ(assembler.pending_versions(), 2u);
  auto done = assembler.add(new_chunks[0]);
  ASSERT_TRUE(done && *done);
  EXPECT_EQ((*done)->version, 2);
  test::expect_maps_equal((*done)->map, *new_map.map);
  EXPECT_EQ(assembler.pending_versions(), 0u);
}

TEST(DdsSnapshotConvert, EmptyMapIsOneEmptyChunk) {
  const bus::MapMessage m{7, 1.5, std::make_shared<const GaussianMap>(3)};
  const auto chunks = chunks_of(m, 100);
  ASSERT_EQ(chunks.size(), 1u);
  bus::MapAssembler assembler;
  auto r = assembler.add(chunks[0]);
  ASSERT_TRUE(r && *r);
  EXPECT_EQ((*r)->map.size(), 0u);
  EXPECT_EQ((*r)->map.sh_degree(), 3);
}

TEST(DdsSnapshotConvert, MalformedChunksAreRejected) {
  const bus::MapMessage m = message(4, 200, 1);
  auto chunks = chunks_of(m, 100);
  bus::MapAssembler assembler;

  auto short_means = chunks[0];
  short_means.means._length -= 3;
  auto r = assembler.add(short_means);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kParseError);
  EXPECT_NE(r.error().detail.find("version 4 chunk 0"), std::string::npos) << r.error().detail;

  auto bad_index = chunks[1];
  bad_index.chunk_index = 2;
  EXPECT_FALSE(assembler.add(bad_index));
  auto bad_degree = chunks[1];
  bad_degree.sh_degree = 4;
  EXPECT_FALSE(assembler.add(bad_degree));
  auto beyond = chunks[1];
  beyond.first_gaussian = 150;
  EXPECT_FALSE(assembler.add(beyond));

  ASSERT_FALSE(*assembler.add(chunks[0]));
  auto other_count = chunks[1];
  other_count.chunk_count = 3;
  other_count.total_gaussians = 300;
  EXPECT_FALSE(assembler.add(other_count));  // disagrees with chunk 0 of version 4
  auto r2 = assembler.add(chunks[1]);
  ASSERT_TRUE(r2 && *r2);
  test::expect_maps_equal((*r2)->map, *m.map);
}

}  // namespace
}  // namespace splatmap
