// splatmap eval ate|rpe|image: trajectory and image metrics of files on disk. The math lives in
// core/eval; this file reads the files, calls it, and prints text (one "name value unit" line per
// figure) or, with --json, exactly one JSON object on stdout. Input problems go to stderr, exit 2.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>

#include "core/eval/ate.hpp"
#include "core/eval/image_metrics.hpp"
#include "core/eval/rpe.hpp"
#include "service/cli/commands.hpp"
#include "service/io/file_io.hpp"

namespace splatmap::cli {
namespace {

constexpr int kExitBadInput = 2;  // commands.hpp: bad arguments or input files

struct TrajectoryArgs {
  std::string reference_path;
  std::string estimate_path;
  AteConfig ate;
  RpeConfig rpe;
  bool no_align = false;
  bool json = false;
};

struct ImageArgs {
  std::string a_path;
  std::string b_path;
  std::string depth_path;
  double depth_factor = 5000.0;  ///< depth PNG units per metre (TUM: 5000)
  bool json = false;
};

int fail(const std::string& command, const std::string& message) {
  std::cerr << "splatmap eval " << command << ": " << message << "\n";
  return kExitBadInput;
}

void print_line(const char* name, double value, const char* unit) {
  std::printf("%-15s%.6f%s%s\n", name, value, *unit != '\0' ? " " : "", unit);
}

nlohmann::json stats_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"max", s.max},
          {"min", s.min},   {"std", s.std},   {"count", s.count}};
}

// Reads both trajectories; on failure prints the error (which names the file) and returns false.
bool read_trajectories(const std::string& command, const TrajectoryArgs& args, Trajectory& ref,
                       Trajectory& est) {
  for (auto [path, out] : {std::pair{&args.reference_path, &ref}, {&args.estimate_path, &est}}) {
    Result<Trajectory> traj = read_tum_trajectory_file(*path);
    if (!traj) {
      fail(command, traj.error().to_string());
      return false;
    }
    *out = std::move(traj).value();
  }
  return true;
}

int run_ate(TrajectoryArgs args) {
  Trajectory ref, est;
  if (!read_trajectories("ate", args, ref, est)) return kExitBadInput;
  args.ate.align = !args.no_align;
  const Result<AteResult> ate = compute_ate(ref, est, args.ate);
  if (!ate) {
    return fail("ate",
                args.reference_path + " vs " + args.estimate_path + ": " + ate.error().to_string());
  }
  const ErrorStats& s = ate->error_m;
  if (args.json) {
    std::cout << stats_json(s).dump() << "\n";
    return 0;
  }
  for (auto [name, value] : {std::pair{"rmse", s.rmse},
                             {"mean", s.mean},
                             {"median", s.median},
                             {"max", s.max},
                             {"min", s.min},
                             {"std", s.std}}) {
    print_line(name, value, "m");
  }
  std::printf("%-15s%zu\n", "count", s.count);
  if (args.ate.with_scale) std::printf("%-15s%.6f\n", "scale", ate->T_ref_est.scale);
  return 0;
}

int run_rpe(const TrajectoryArgs& args) {
  Trajectory ref, est;
  if (!read_trajectories("rpe", args, ref, est)) return kExitBadInput;
  const Result<RpeResult> rpe = compute_rpe(ref, est, args.rpe);
  if (!rpe) {
    return fail("rpe",
                args.reference_path + " vs " + args.estimate_path + ": " + rpe.error().to_string());
  }
  const ErrorStats& t = rpe->translation_m;
  const ErrorStats& r = rpe->rotation_deg;
  if (args.json) {
    const nlohmann::json j = {
        {"trans_rmse", t.rmse},       {"trans_mean", t.mean},   {"trans_median", t.median},
        {"trans_max", t.max},         {"rot_rmse_deg", r.rmse}, {"rot_mean_deg", r.mean},
        {"rot_median_deg", r.median}, {"rot_max_deg", r.max},   {"count", t.count}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  for (auto [name, value] : {std::pair{"trans_rmse", t.rmse},
                             {"trans_mean", t.mean},
                             {"trans_median", t.median},
                             {"trans_max", t.max}}) {
    print_line(name, value, "m");
  }
  for (auto [name, value] : {std::pair{"rot_rmse", r.rmse},
                             {"rot_mean", r.mean},
                             {"rot_median", r.median},
                             {"rot_max", r.max}}) {
    print_line(name, value, "deg");
  }
  std::printf("%-15s%zu\n", "count", t.count);
  return 0;
}

// Decodes an image file with OpenCV; on failure returns an Error naming the file.
Result<cv::Mat> read_image(const std::string& path, int flags) {
  if (!std::filesystem::exists(path)) {
    return Error{ErrorCode::kMissingFile, path + ": no such file"};
  }
  cv::Mat image = cv::imread(path, flags);
  if (image.empty()) return Error{ErrorCode::kCorruptImage, path + ": not a decodable image"};
  return image;
}

// Valid-depth mask from a 16-bit depth PNG; empty Mat when no depth was given.
Result<cv::Mat> read_depth_mask(const ImageArgs& args) {
  if (args.depth_path.empty()) return cv::Mat();
  Result<cv::Mat> raw = read_image(args.depth_path, cv::IMREAD_ANYDEPTH);
  if (!raw) return raw.error();
  if (raw->type() != CV_16UC1) {
    return Error{ErrorCode::kBadDepthFormat, args.depth_path + ": depth must be 16-bit, 1 channel"};
  }
  cv::Mat depth_m;
  raw->convertTo(depth_m, CV_32FC1, 1.0 / args.depth_factor);
  return valid_depth_mask(depth_m);
}

int run_image(const ImageArgs& args) {
  // imread gives B, G, R; the metrics average over channels, so the order does not matter.
  Result<cv::Mat> a = read_image(args.a_path, cv::IMREAD_COLOR);
  if (!a) return fail("image", a.error().to_string());
  Result<cv::Mat> b = read_image(args.b_path, cv::IMREAD_COLOR);
  if (!b) return fail("image", b.error().to_string());
  Result<cv::Mat> mask = read_depth_mask(args);
  if (!mask) return fail("image", mask.error().to_string());
  const Result<double> psnr = compute_psnr(*a, *b, *mask);
  const Result<double> ssim = compute_ssim(*a, *b, *mask);
  if (!psnr || !ssim) {
    const Error& e = psnr ? ssim.error() : psnr.error();
    return fail("image", args.a_path + " vs " + args.b_path + ": " + e.to_string());
  }
  if (args.json) {
    // JSON has no infinity: equal images (PSNR = +inf) give "psnr": null.
    nlohmann::json j = {{"psnr", nullptr}, {"ssim", *ssim}};
    if (std::isfinite(*psnr)) j["psnr"] = *psnr;
    std::cout << j.dump() << "\n";
    return 0;
  }
  print_line("psnr", *psnr, "dB");
  print_line("ssim", *ssim, "");
  return 0;
}

void add_trajectory_inputs(CLI::App& cmd, TrajectoryArgs& args, double& max_diff_s) {
  cmd.add_option("reference", args.reference_path, "Ground-truth trajectory (TUM text)")
      ->required();
  cmd.add_option("estimate", args.estimate_path, "Estimated trajectory (TUM text)")->required();
  cmd.add_option("--max-diff", max_diff_s, "Largest timestamp difference of a pair, s")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd.add_flag("--json", args.json, "Print one JSON object");
}

}  // namespace

void register_eval_commands(CLI::App& app, int& exit_code) {
  CLI::App* eval =
      app.add_subcommand("eval", "Trajectory (ATE, RPE) and image (PSNR, SSIM) metrics");
  eval->require_subcommand(1);

  auto ate_args = std::make_shared<TrajectoryArgs>();
  CLI::App* ate = eval->add_subcommand("ate", "Absolute trajectory error after Umeyama alignment");
  add_trajectory_inputs(*ate, *ate_args, ate_args->ate.max_diff_s);
  CLI::Option* no_align = ate->add_flag("--no-align", ate_args->no_align, "Compare unaligned");
  ate->add_flag("--sim3", ate_args->ate.with_scale, "Align with scale (Sim(3))")
      ->excludes(no_align);
  ate->callback([ate_args, &exit_code] { exit_code = run_ate(*ate_args); });

  auto rpe_args = std::make_shared<TrajectoryArgs>();
  CLI::App* rpe = eval->add_subcommand("rpe", "Relative pose error over a fixed time interval");
  add_trajectory_inputs(*rpe, *rpe_args, rpe_args->rpe.max_diff_s);
  rpe->add_option("--delta", rpe_args->rpe.delta_s, "Interval between the poses of a pair, s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  rpe->callback([rpe_args, &exit_code] { exit_code = run_rpe(*rpe_args); });

  auto image_args = std::make_shared<ImageArgs>();
  CLI::App* image = eval->add_subcommand("image", "PSNR and SSIM of two colour images");
  image->add_option("a", image_args->a_path, "First image")->required();
  image->add_option("b", image_args->b_path, "Second image")->required();
  image->add_option("--depth", image_args->depth_path, "16-bit depth PNG: evaluate valid pixels");
  image->add_option("--depth-factor", image_args->depth_factor, "Depth units per metre")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  image->add_flag("--json", image_args->json, "Print one JSON object");
  image->callback([image_args, &exit_code] { exit_code = run_image(*image_args); });
}

}  // namespace splatmap::cli
