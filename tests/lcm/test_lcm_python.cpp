// An independent client: a file:// log written by LcmBus decodes in PyPI lcm (lcm.EventLog)
// with lcm-gen Python types, and every value matches (decode_log.py checks them).

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "service/bus/lcm_bus.hpp"
#include "service/bus/lcm_convert.hpp"
#include "tests/lcm/lcm_test_util.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/skip.hpp"

namespace splatmap {
namespace {

template <class T>
std::vector<double> as_doubles(std::span<const T> values) {
  return std::vector<double>(values.begin(), values.end());
}

nlohmann::json expected_status(const splatmap_lcm::status_t& s) {
  return {{"utime", s.utime},
          {"uptime_s", s.uptime_s},
          {"frame_index", s.frame_index},
          {"state", s.state},
          {"inlier_ratio", s.inlier_ratio},
          {"coverage", s.coverage},
          {"rms_geo_m", s.rms_geo_m},
          {"rms_photo", s.rms_photo},
          {"coarse_iterations", s.coarse_iterations},
          {"fine_iterations", s.fine_iterations},
          {"fine_loss_initial", s.fine_loss_initial},
          {"fine_loss_final", s.fine_loss_final},
          {"fps", s.fps},
          {"map_size", s.map_size},
          {"map_version", s.map_version},
          {"rss_mib", s.rss_mib},
          {"map_cap", s.map_cap},
          {"compactions", s.compactions},
          {"throttled", s.throttled},
          {"map_bytes_copies", s.map_bytes_copies},
          {"map_bytes_optimizer", s.map_bytes_optimizer},
          {"map_bytes_rasterizers", s.map_bytes_rasterizers},
          {"map_bytes_keyframes", s.map_bytes_keyframes},
          {"masked_fraction", s.masked_fraction},
          {"mask_iou", s.mask_iou},
          {"prior_failures", s.prior_failures},
          {"masks_received", s.masks_received},
          {"masks_rejected", s.masks_rejected},
          {"breaker_trips", s.breaker_trips},
          {"frames_read", s.frames_read},
          {"frames_skipped", s.frames_skipped},
          {"frames_dropped", s.frames_dropped},
          {"keyframes", s.keyframes},
          {"keyframes_dropped", s.keyframes_dropped},
          {"lost_frames", s.lost_frames},
          {"publish_dropped", s.publish_dropped},
          {"errors", s.errors},
          {"source", s.source},
          {"source_state", s.source_state}};
}

nlohmann::json expected_map(const bus::MapMessage& m, int chunk_count) {
  const GaussianMap& g = *m.map;
  return {{"version", m.version},
          {"utime", bus::to_utime(m.t_s)},
          {"chunk_count", chunk_count},
          {"total_gaussians", g.size()},
          {"sh_degree", g.sh_degree()},
          {"means", as_doubles(g.means())},
          {"log_scales", as_doubles(g.log_scales())},
          {"quats", as_doubles(g.quats())},
          {"opacity_logits", as_doubles(g.opacity_logits())},
          {"sh_dc", as_doubles(g.sh_dc())},
          {"sh_rest", as_doubles(g.sh_rest())}};
}

TEST(LcmPython, DaemonLogDecodesInPypiLcm) {
  const std::string python = SPLATMAP_PYTHON;
  if (python.empty()) SPLATMAP_SKIP_OR_FAIL("SPLATMAP_PYTHON is not set (configure with it)");
  if (test::run_shell("'" + python + "' -c 'import lcm' 2>&1").exit_code != 0) {
    SPLATMAP_SKIP_OR_FAIL("'import lcm' fails in " << python << " (deploy/install-deps.sh)");
  }
  const std::filesystem::path dir = test::temp_path("python");
  std::filesystem::create_directories(dir);
  bus::LcmConfig config;
  config.url = "file://" + (dir / "daemon.lcmlog").string() + "?mode=w";
  config.map_chunk_gaussians = 4;
  Vector6d xi;
  xi << 0.5, -0.25, 1.5, -0.3, 0.7, 0.2;
  const bus::PoseMessage pose{7, 1305031236.193597, SE3::exp(xi), TrackingState::kTracking};
  bus::StatusMessage status;
  status.t_s = pose.t_s, status.uptime_s = 3.5, status.frame_index = 7, status.fps = 28.5;
  status.state = TrackingState::kLost, status.quality.inlier_ratio = 0.625;
  status.map_size = 10, status.map_version = 2, status.frames_skipped = 1, status.errors = 4;
  status.masking = {0.25, 0.5, 1, 2, 3, 4};
  status.source = "lcmlog:/tmp/x.lcmlog", status.source_state = "streaming";
  const bus::MapMessage map{2, 1305031236.1, std::make_shared<GaussianMap>(test::test_map(10, 1))};
  {
    auto lcm_bus = bus::LcmBus::open(config);
    ASSERT_TRUE(lcm_bus) << lcm_bus.error().to_string();
    ASSERT_FALSE((*lcm_bus)->publish_pose(pose));
    ASSERT_FALSE((*lcm_bus)->publish_status(status));
    ASSERT_FALSE((*lcm_bus)->publish_map(map));
  }
  const splatmap_lcm::pose_t p = bus::to_lcm_pose(pose.t_s, pose.T_w_c);
  const nlohmann::json expected = {
      {"pose",
       {{"utime", p.utime},
        {"pos", std::vector<double>(p.pos, p.pos + 3)},
        {"orientation", std::vector<double>(p.orientation, p.orientation + 4)}}},
      {"status", expected_status(bus::to_lcm_status(status))},
      {"map", expected_map(map, bus::map_chunk_count(10, 4))}};
  std::ofstream(dir / "expected.json") << expected.dump();
  const auto r = test::run_shell(
      "'" + python +
      "' '" SPLATMAP_TEST_SOURCE_DIR "/lcm/decode_log.py' '" SPLATMAP_LCM_PY_DIR "' '" +
      (dir / "daemon.lcmlog").string() + "' '" + (dir / "expected.json").string() + "' 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("decoded and matched: 1 pose, 1 status, 3 map chunks, 10 Gaussians"),
            std::string::npos)
      << r.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace splatmap
