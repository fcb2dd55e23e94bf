#include "service/cli/source_options.hpp"

namespace splatmap::cli {

void add_source_options(CLI::App& cmd, SourceConfig& c) {
  cmd.add_option("--source", c.spec, "synthetic | tum:PATH | replica:PATH | lcmlog:FILE")
      ->capture_default_str();
  cmd.add_flag("--realtime", c.pacing.real_time, "Replay at the timestamps' pace");
  cmd.add_option("--speed", c.pacing.speed, "Real-time replay speed factor")->capture_default_str();
  // Synthetic scene.
  cmd.add_option("--frames", c.synthetic.num_frames, "synthetic: number of frames")
      ->capture_default_str();
  cmd.add_option("--seed", c.synthetic.seed, "synthetic: seed")->capture_default_str();
  cmd.add_flag("--moving-object", c.synthetic.moving_object, "synthetic: add a walking person");
  cmd.add_flag_callback(
      "--person-approach", [&c] { c.synthetic.moving_object = c.synthetic.person_approach = true; },
      "synthetic: the person walks up to the camera (implies --moving-object)");
  cmd.add_flag("--depth-noise", c.synthetic.depth_noise, "synthetic: Kinect-like noise and holes");
  cmd.add_option("--threads", c.synthetic.num_threads, "synthetic: render threads")
      ->capture_default_str();
  // Datasets.
  cmd.add_option("--max-dt", c.tum.max_dt_s, "tum: rgb/depth association tolerance, s")
      ->capture_default_str();
  cmd.add_option("--depth-factor", c.tum.depth_factor, "tum: depth PNG units per metre");
  cmd.add_option("--intrinsics", c.tum.intrinsics, "tum: auto | fr1 | fr2 | fr3")
      ->capture_default_str();
  auto* cam = cmd.add_option_function<std::vector<double>>(
      "--camera",
      [&c](const std::vector<double>& v) {
        PinholeCamera k;
        k.fx = v[0], k.fy = v[1], k.cx = v[2], k.cy = v[3];
        k.width = static_cast<int>(v[4]), k.height = static_cast<int>(v[5]);
        c.tum.camera = k;
      },
      "tum: explicit intrinsics fx fy cx cy width height");
  cam->expected(6)->delimiter(',');
  cmd.add_flag("!--no-undistort", c.tum.undistort, "tum: keep lens distortion");
  cmd.add_option("--rate", c.replica.rate_hz, "replica: frame rate used for timestamps, Hz")
      ->capture_default_str();
}

}  // namespace splatmap::cli
