#include <gtest/gtest.h>

#include "drivers/source_factory.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap {
namespace {

TEST(SourceFactory, OpensSyntheticByDefault) {
  SourceConfig c;
  c.synthetic.num_frames = 3;
  auto src = open_source(c);
  ASSERT_TRUE(src) << src.error().to_string();
  EXPECT_EQ((*src)->info().name, "synthetic");
  RgbdFrame f;
  int frames = 0;
  while ((*src)->next(f).status == ReadStatus::kFrame) ++frames;
  EXPECT_EQ(frames, 3);
}

TEST(SourceFactory, RejectsBadSpecsWithAClearMessage) {
  SourceConfig c;
  c.spec = "kinect";
  auto r = open_source(c);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().detail.find("unknown source 'kinect'"), std::string::npos);
  c.spec = "tum:";
  EXPECT_NE(open_source(c).error().detail.find("needs a path"), std::string::npos);
  c.spec = "synthetic:extra";
  EXPECT_FALSE(open_source(c));
  c.spec = "tum:/nonexistent/folder";
  EXPECT_FALSE(open_source(c));
  c.spec = "synthetic";
  c.synthetic.num_frames = 0;
  EXPECT_NE(open_source(c).error().detail.find("synthetic.num_frames"), std::string::npos);
}

TEST(SourceFactory, OpensTumFoldersAndPacesThemOnRequest) {
  SKIP_WITHOUT_DATA("o3d_icl_livingroom_synth5");
  SourceConfig c;
  c.spec = "tum:" + test::data_path("o3d_icl_livingroom_synth5").string();
  c.pacing.real_time = true;
  c.pacing.speed = 100.0;
  auto src = open_source(c);
  ASSERT_TRUE(src) << src.error().to_string();
  RgbdFrame f;
  int frames = 0;
  while ((*src)->next(f).status == ReadStatus::kFrame) ++frames;
  EXPECT_EQ(frames, 5);
  EXPECT_EQ((*src)->stats().frames_delivered, 5);
  c.pacing.speed = 0.0;
  EXPECT_FALSE(open_source(c));
}

}  // namespace
}  // namespace splatmap
