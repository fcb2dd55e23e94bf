#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <limits>
#include <string>

#include "core/map/ply_codec.hpp"
#include "map_fixtures.hpp"
#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"

namespace splatmap {
namespace {

using test::append_f32_le;
using test::append_f64_le;

TEST(PlyCodec, RoundTripIsBitExactForEveryShDegree) {
  for (int degree = 0; degree <= kMaxShDegree; ++degree) {
    const GaussianMap map = test::random_map(degree, 57, 1234u + static_cast<uint32_t>(degree));
    auto decoded = decode_ply(encode_ply(map));
    ASSERT_TRUE(decoded) << decoded.error().to_string();
    EXPECT_EQ(decoded->sh_degree(), degree);
    EXPECT_TRUE(test::maps_bit_equal(map, *decoded)) << "degree " << degree;
    EXPECT_FALSE(decoded->validate().has_value());
  }
}

TEST(PlyCodec, EmptyMapRoundTrips) {
  auto decoded = decode_ply(encode_ply(GaussianMap(3)));
  ASSERT_TRUE(decoded) << decoded.error().to_string();
  EXPECT_EQ(decoded->size(), 0u);
  EXPECT_EQ(decoded->sh_degree(), 3);
}

TEST(PlyCodec, HeaderTextIsExact) {
  const std::string degree0 =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\n"
      "property float opacity\n"
      "property float scale_0\nproperty float scale_1\nproperty float scale_2\n"
      "property float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\n"
      "end_header\n";
  const std::string ply0 = encode_ply(test::formula_map(0, 2));
  EXPECT_EQ(ply0.substr(0, test::header_size(ply0)), degree0);

  const std::string ply3 = encode_ply(test::formula_map(3, 1));
  const std::string header3 = ply3.substr(0, test::header_size(ply3));
  std::string order;  // property names, space separated
  for (size_t at = header3.find("property float "); at != std::string::npos;
       at = header3.find("property float ", at + 1)) {
    const size_t begin = at + std::string("property float ").size();
    order += (order.empty() ? "" : " ") + header3.substr(begin, header3.find('\n', at) - begin);
  }
  std::string expected = "x y z nx ny nz f_dc_0 f_dc_1 f_dc_2";
  for (int k = 0; k < 45; ++k) expected += " f_rest_" + std::to_string(k);
  expected += " opacity scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3";
  EXPECT_EQ(order, expected);
  EXPECT_EQ(header3.find('\r'), std::string::npos);
  EXPECT_EQ(header3.rfind("ply\nformat binary_little_endian 1.0\nelement vertex 1\n", 0), 0u);
}

TEST(PlyCodec, FileSizeIsHeaderPlusRows) {
  const size_t props[] = {17, 26, 41, 62};  // 14 fixed + 3 ((d+1)^2 - 1) f_rest
  for (int degree = 0; degree <= kMaxShDegree; ++degree) {
    const size_t n = 13;
    const std::string ply = encode_ply(test::formula_map(degree, n));
    EXPECT_EQ(ply.size(), test::header_size(ply) + n * 4 * props[degree]) << "degree " << degree;
  }
}

TEST(PlyCodec, BodyIsLittleEndianWithZeroNormals) {
  GaussianMap map(0);
  GaussianParams p;
  p.mean = {1.0f, -2.0f, 0.5f};
  map.push_back(p);
  const std::string ply = encode_ply(map);
  const std::string body = ply.substr(test::header_size(ply));
  EXPECT_EQ(body.substr(0, 4), std::string("\x00\x00\x80\x3f", 4));       // 1.0f
  EXPECT_EQ(body.substr(4, 4), std::string("\x00\x00\x00\xc0", 4));       // -2.0f
  EXPECT_EQ(body.substr(12, 12), std::string(12, '\0'));                  // nx ny nz
  EXPECT_EQ(body.substr(13 * 4, 4), std::string("\x00\x00\x80\x3f", 4));  // rot_0 = w = 1
}

/// A degree-1 file written by hand: CRLF, comments, an element before and after the vertices,
/// shuffled property order, extra uchar/double properties, no normals, and a non-unit rotation.
std::string hand_written_ply(const GaussianMap& map) {
  std::string h = "ply\r\nformat binary_little_endian 1.0\r\ncomment made by hand\r\n";
  h += "obj_info anything\r\nelement camera 1\r\nproperty float fx\r\nproperty uchar id\r\n";
  h += "element vertex " + std::to_string(map.size()) + "\r\n";
  const char* names[] = {"rot_3",      "rot_2",   "rot_1",   "rot_0", "opacity", "red",
                         "scale_2",    "scale_1", "scale_0", "z",     "y",       "x",
                         "confidence", "f_dc_2",  "f_dc_1",  "f_dc_0"};
  for (const char* name : names) {
    const std::string type = name == std::string("red")          ? "uchar"
                             : name == std::string("confidence") ? "double"
                                                                 : "float32";
    h += "property " + type + " " + name + "\r\n";
  }
  for (int k = 8; k >= 0; --k) h += "property float f_rest_" + std::to_string(k) + "\r\n";
  h += "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n";
  append_f32_le(h, 500.0f);
  h.push_back('\x07');
  for (size_t i = 0; i < map.size(); ++i) {
    const GaussianParams p = map.get(i);
    for (int k = 3; k >= 0; --k) append_f32_le(h, 2.0f * p.quat[k]);  // norm 2
    append_f32_le(h, p.opacity_logit);
    h.push_back('\xff');
    for (int k = 2; k >= 0; --k) append_f32_le(h, p.log_scale[k]);
    for (int k = 2; k >= 0; --k) append_f32_le(h, p.mean[k]);
    append_f64_le(h, 0.125);
    for (int k = 2; k >= 0; --k) append_f32_le(h, p.sh_dc[k]);
    for (int k = 8; k >= 0; --k) append_f32_le(h, p.sh_rest[static_cast<size_t>(k)]);
  }
  h += std::string("\x03\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00", 13);  // face
  return h;
}

TEST(PlyCodec, DecodesAnyPropertyOrderWithExtrasAndCrlf) {
  const GaussianMap map = test::formula_map(1, 7);
  auto decoded = decode_ply(hand_written_ply(map));
  ASSERT_TRUE(decoded) << decoded.error().to_string();
  EXPECT_TRUE(test::maps_bit_equal(map, *decoded));  // formula quaternions are exact after /2
}

TEST(PlyCodec, NormalisesQuaternions) {
  GaussianMap map(0);
  GaussianParams p;
  p.quat = {3.0f, 0.0f, 4.0f, 0.0f};
  map.push_back(p);
  auto decoded = decode_ply(encode_ply(map));
  ASSERT_TRUE(decoded) << decoded.error().to_string();
  EXPECT_FLOAT_EQ(decoded->quats()[0], 0.6f);
  EXPECT_FLOAT_EQ(decoded->quats()[2], 0.8f);
}

TEST(MapFile, WriteReadRoundTripAndErrors) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("splatmap_test_map_file_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const GaussianMap map = test::random_map(2, 20, 7u);
  ASSERT_FALSE(write_ply_file(dir / "m" / "map.ply", map).has_value());
  auto back = read_ply_file(dir / "m" / "map.ply");
  ASSERT_TRUE(back) << back.error().to_string();
  EXPECT_TRUE(test::maps_bit_equal(map, *back));

  EXPECT_EQ(read_ply_file(dir / "missing.ply").error().code, ErrorCode::kMissingFile);
  GaussianMap bad = map;
  bad.opacity_logits()[4] = std::numeric_limits<float>::quiet_NaN();
  const Status err = write_ply_file(dir / "bad.ply", bad);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("gaussian 4"), std::string::npos) << err->detail;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.ply"));
  ASSERT_FALSE(write_file_atomic(dir / "junk.ply", "ply\nnot really\n").has_value());
  auto junk = read_ply_file(dir / "junk.ply");
  ASSERT_FALSE(junk);
  EXPECT_NE(junk.error().detail.find("junk.ply"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace splatmap
