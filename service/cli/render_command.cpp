// `splatmap render --map map.ply --trajectory T.txt --camera fx,fy,cx,cy,w,h [--every N]
// [--out DIR]`: renders colour and depth of a saved map at the poses of a TUM trajectory, as a
// TUM-layout folder (rgb/<t>.png, depth/<t>.png at depth factor 5000 where the rendered opacity
// is at least --min-alpha, else 0; rgb.txt, depth.txt, associations.txt, camera.yaml), so a
// render can be fed back as a source (`--source tum:DIR`).

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/mapping/mapping_loss.hpp"
#include "core/raster/rasterizer.hpp"
#include "service/cli/commands.hpp"
#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"
#include "service/runtime/thread_pool.hpp"

namespace splatmap::cli {
namespace {

constexpr double kDepthFactor = 5000.0;  // TUM depth PNG units per metre
constexpr double kMaxDepthPng = 65535.0;

struct RenderOptions {
  std::filesystem::path map, trajectory, out = "out/render";
  std::vector<double> camera;  // fx, fy, cx, cy, width, height
  int every = 1;
  int threads = 2;
  double min_alpha = 0.5;
};

std::string stamp(double t_s) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(6);
  s << t_s;
  return s.str();
}

/// Rendered depth D / O where O >= min_alpha, as 16-bit TUM depth (0 elsewhere).
cv::Mat depth_png(const raster::RenderOutput& r, double min_alpha) {
  cv::Mat out(r.height, r.width, CV_16UC1, cv::Scalar(0));
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const size_t p = static_cast<size_t>(y) * r.width + x;
      if (r.alpha[p] < min_alpha) continue;
      const double d = r.depth[p] / r.alpha[p] * kDepthFactor;
      if (d > 0.0 && d <= kMaxDepthPng)
        out.at<uint16_t>(y, x) = static_cast<uint16_t>(std::lround(d));
    }
  }
  return out;
}

int run_render(const RenderOptions& o) {
  if (o.camera.size() != 6 || o.camera[4] < 1 || o.camera[5] < 1 || o.camera[0] <= 0 ||
      o.camera[1] <= 0) {
    spdlog::error("--camera must be fx,fy,cx,cy,width,height with positive focal lengths and size");
    return 2;
  }
  PinholeCamera cam;
  cam.fx = o.camera[0];
  cam.fy = o.camera[1];
  cam.cx = o.camera[2];
  cam.cy = o.camera[3];
  cam.width = static_cast<int>(o.camera[4]);
  cam.height = static_cast<int>(o.camera[5]);
  Result<GaussianMap> map = read_ply_file(o.map);
  if (!map) {
    spdlog::error("{}", map.error().to_string());
    return 2;
  }
  Result<Trajectory> poses = read_tum_trajectory_file(o.trajectory);
  if (!poses) {
    spdlog::error("{}", poses.error().to_string());
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(o.out / "rgb", ec);
  std::filesystem::create_directories(o.out / "depth", ec);
  ThreadPool pool(o.threads);
  raster::Rasterizer raster(raster::RasterConfig{}, pool);
  std::string rgb_list = "# color images rendered by splatmap render\n# timestamp filename\n";
  std::string depth_list = "# depth maps rendered by splatmap render\n# timestamp filename\n";
  std::string assoc;
  cv::Mat rgb8, bgr8;
  int written = 0;
  for (size_t i = 0; i < poses->size(); i += static_cast<size_t>(o.every)) {
    const StampedPose& p = (*poses)[i];
    const raster::RenderOutput& r =
        raster.forward(*map, raster::RenderView{cam, p.T_w_c.inverse(), Eigen::Vector3f::Zero()});
    render_to_rgb8(r, rgb8);
    cv::cvtColor(rgb8, bgr8, cv::COLOR_RGB2BGR);
    const std::string t = stamp(p.t_s);
    const std::string rgb_name = "rgb/" + t + ".png", depth_name = "depth/" + t + ".png";
    if (!cv::imwrite((o.out / rgb_name).string(), bgr8) ||
        !cv::imwrite((o.out / depth_name).string(), depth_png(r, o.min_alpha))) {
      spdlog::error("cannot write images in {}", o.out.string());
      return 1;
    }
    rgb_list += t + " " + rgb_name + "\n";
    depth_list += t + " " + depth_name + "\n";
    assoc += t + " " + rgb_name + " " + t + " " + depth_name + "\n";
    ++written;
  }
  std::ostringstream yaml;
  yaml.precision(17);
  yaml << "# intrinsics of a splatmap render (no distortion)\nwidth: " << cam.width
       << "\nheight: " << cam.height << "\nfx: " << cam.fx << "\nfy: " << cam.fy
       << "\ncx: " << cam.cx << "\ncy: " << cam.cy << "\ndepth_factor: " << kDepthFactor << "\n";
  for (const auto& [name, text] : {std::pair<const char*, const std::string&>{"rgb.txt", rgb_list},
                                   {"depth.txt", depth_list},
                                   {"associations.txt", assoc}}) {
    if (auto e = write_file_atomic(o.out / name, text)) {
      spdlog::error("{}", e->to_string());
      return 1;
    }
  }
  if (auto e = write_file_atomic(o.out / "camera.yaml", yaml.str())) {
    spdlog::error("{}", e->to_string());
    return 1;
  }
  spdlog::info("rendered {} views of {} ({} Gaussians) into {}", written, o.map.string(),
               map->size(), o.out.string());
  return 0;
}

}  // namespace

void register_render_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a saved map at a trajectory's poses into a TUM-layout folder");
  cmd->add_option("--map", opts->map, "Map (PLY)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--trajectory", opts->trajectory, "Camera-to-world poses (TUM format)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--camera", opts->camera, "fx,fy,cx,cy,width,height")->required()->delimiter(',');
  cmd->add_option("--every", opts->every, "Render every n-th pose")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--min-alpha", opts->min_alpha, "Depth only where the opacity reaches this")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--threads", opts->threads, "Rasterizer threads")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--out", opts->out, "Output folder")->capture_default_str();
  cmd->callback([opts, &exit_code] { exit_code = run_render(*opts); });
}

}  // namespace splatmap::cli
