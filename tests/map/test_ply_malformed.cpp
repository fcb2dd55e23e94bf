#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <random>
#include <string>

#include "core/map/ply_codec.hpp"
#include "map_fixtures.hpp"

namespace splatmap {
namespace {

/// Asserts decoding fails with kParseError and a detail containing `needle`.
::testing::AssertionResult fails_with(const std::string& bytes, const std::string& needle) {
  auto r = decode_ply(bytes);
  if (r) return ::testing::AssertionFailure() << "decoded, expected error '" << needle << "'";
  if (r.error().code != ErrorCode::kParseError) {
    return ::testing::AssertionFailure() << "wrong code: " << r.error().to_string();
  }
  if (r.error().detail.find(needle) == std::string::npos) {
    return ::testing::AssertionFailure() << "'" << r.error().detail << "' lacks '" << needle << "'";
  }
  return ::testing::AssertionSuccess();
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

/// Overwrites float property `k` (file order) of vertex `i` in an encoded degree-0 file.
std::string with_value(std::string ply, size_t i, size_t k, float v) {
  constexpr size_t kProps = 17;
  std::string bytes;
  test::append_f32_le(bytes, v);
  ply.replace(test::header_size(ply) + (i * kProps + k) * 4, 4, bytes);
  return ply;
}

TEST(PlyMalformed, TruncatedDataNamesTheShortfall) {
  const std::string ply = encode_ply(test::formula_map(1, 5));
  EXPECT_TRUE(fails_with(ply.substr(0, ply.size() - 1), "truncated"));
  EXPECT_TRUE(fails_with(ply.substr(0, test::header_size(ply)), "truncated"));
  EXPECT_TRUE(fails_with(ply.substr(0, test::header_size(ply) - 1), "end_header"));
}

TEST(PlyMalformed, MissingPropertyIsNamed) {
  const std::string ply = encode_ply(test::formula_map(0, 3));
  EXPECT_TRUE(fails_with(replace_once(ply, "property float scale_1\n", ""), "'scale_1'"));
  EXPECT_TRUE(
      fails_with(replace_once(ply, "property float rot_0\n", ""), "missing property 'rot_0'"));
  EXPECT_TRUE(fails_with(replace_once(ply, "property float y\n", "property float q\n"), "'y'"));
}

TEST(PlyMalformed, BadFRestCountOrTypes) {
  const std::string ply = encode_ply(test::formula_map(1, 3));
  EXPECT_TRUE(fails_with(replace_once(ply, "property float f_rest_8\n", ""), "8 f_rest"));
  EXPECT_TRUE(fails_with(
      replace_once(ply, "property float f_rest_8\n", "property float f_rest_9\n"), "'f_rest_8'"));
  EXPECT_TRUE(
      fails_with(replace_once(ply, "property float x\n", "property double x\n"), "'x' is double"));
  EXPECT_TRUE(
      fails_with(replace_once(ply, "property float x\n", "property float x\nproperty float x\n"),
                 "duplicate property 'x'"));
  EXPECT_TRUE(fails_with(replace_once(ply, "property float x\n", "property half x\n"), "property"));
  EXPECT_TRUE(
      fails_with(replace_once(ply, "property float nx\n", "property list uchar int nx\n"), "list"));
}

TEST(PlyMalformed, OtherFormatsAreRefused) {
  const std::string ply = encode_ply(test::formula_map(0, 1));
  EXPECT_TRUE(
      fails_with(replace_once(ply, "binary_little_endian", "ascii"), "ascii not supported"));
  EXPECT_TRUE(fails_with(replace_once(ply, "binary_little_endian", "binary_big_endian"),
                         "binary_big_endian not supported"));
  EXPECT_TRUE(fails_with(replace_once(ply, "1.0\n", "2.0\n"), "format"));
  EXPECT_TRUE(fails_with(replace_once(ply, "format binary_little_endian 1.0\n", ""), "format"));
  EXPECT_TRUE(fails_with("PLY\n" + ply.substr(4), "not a PLY"));
  EXPECT_TRUE(fails_with(replace_once(ply, "element vertex 1", "element vertex -1"), "count"));
  EXPECT_TRUE(fails_with(replace_once(ply, "element vertex 1", "element vertex 1x"), "count"));
  EXPECT_TRUE(fails_with(
      replace_once(ply, "element vertex 1", "element vertex 99999999999999999999"), "count"));
  EXPECT_TRUE(
      fails_with(replace_once(ply, "element vertex", "element point"), "no element 'vertex'"));
}

TEST(PlyMalformed, NonFiniteValuesNameVertexAndProperty) {
  const std::string ply = encode_ply(test::formula_map(0, 5));
  constexpr size_t kOpacity = 9;
  constexpr size_t kRot2 = 15;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(fails_with(with_value(ply, 3, kOpacity, nan), "vertex 3: property 'opacity' is NaN"));
  EXPECT_TRUE(
      fails_with(with_value(ply, 4, kRot2, -inf), "vertex 4: property 'rot_2' is infinite"));
  // A NaN in the ignored normals is harmless.
  EXPECT_TRUE(decode_ply(with_value(ply, 1, 4, nan)));
  std::string zero_quat = ply;
  for (size_t k = 13; k < 17; ++k) zero_quat = with_value(zero_quat, 2, k, 0.0f);
  EXPECT_TRUE(fails_with(zero_quat, "vertex 2: rot_0..rot_3 is zero"));
}

TEST(PlyMalformed, EveryTruncationOfAValidFileFails) {
  const std::string ply = encode_ply(test::formula_map(1, 4));
  for (size_t len = 0; len < ply.size(); ++len) {
    auto r = decode_ply(std::string_view(ply.data(), len));
    ASSERT_FALSE(r) << "length " << len;
    EXPECT_EQ(r.error().code, ErrorCode::kParseError);
  }
  EXPECT_TRUE(decode_ply(ply));
}

TEST(PlyMalformed, RandomGarbageNeverCrashes) {
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::string ply = encode_ply(test::formula_map(2, 3));
  const size_t header = test::header_size(ply);
  for (int iter = 0; iter < 3000; ++iter) {
    std::string bytes = ply;
    const int flips = 1 + iter % 4;
    for (int f = 0; f < flips; ++f) {
      // Half the mutations hit the header, where parsing decisions are made.
      const size_t limit = iter % 2 == 0 ? header : bytes.size();
      bytes[std::uniform_int_distribution<size_t>(0, limit - 1)(rng)] =
          static_cast<char>(byte(rng));
    }
    if (iter % 3 == 0) {
      bytes.resize(std::uniform_int_distribution<size_t>(0, bytes.size())(rng));
    }
    auto r = decode_ply(bytes);
    if (r) {
      EXPECT_FALSE(r->validate().has_value()) << "iteration " << iter;
    }
  }
  for (int iter = 0; iter < 500; ++iter) {
    std::string bytes(std::uniform_int_distribution<size_t>(0, 400)(rng), '\0');
    for (char& c : bytes) c = static_cast<char>(byte(rng));
    if (iter % 2 == 0) bytes = "ply\n" + bytes;
    EXPECT_FALSE(decode_ply(bytes)) << "iteration " << iter;
  }
}

}  // namespace
}  // namespace splatmap
