#include "drivers/dataset/replica_source.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "drivers/file_read.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

// Numbers per traj.txt line: a 4x4 matrix, row-major.
constexpr int kMatrixEntries = 16;
// Digits in NICE-SLAM's frame file names (frame000000.jpg).
constexpr int kIndexDigits = 6;

struct CamParams {
  PinholeCamera camera;
  double depth_scale = 0.0;  // depth PNG units per metre
};

Result<CamParams> parse_cam_params(const fs::path& path, const std::string& text) {
  const nlohmann::json root = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  auto bad = [&](const std::string& why) {
    return Error{ErrorCode::kParseError, path.string() + ": " + why};
  };
  if (root.is_discarded()) return bad("not valid JSON");
  if (!root.is_object() || !root.contains("camera") || !root["camera"].is_object()) {
    return bad("expected an object \"camera\"");
  }
  const nlohmann::json& cam = root["camera"];
  for (const char* key : {"w", "h", "fx", "fy", "cx", "cy", "scale"}) {
    if (!cam.contains(key) || !cam[key].is_number()) {
      return bad(std::string("camera.") + key + " must be a number");
    }
  }
  CamParams p;
  p.camera.width = cam["w"].get<int>();
  p.camera.height = cam["h"].get<int>();
  p.camera.fx = cam["fx"].get<double>();
  p.camera.fy = cam["fy"].get<double>();
  p.camera.cx = cam["cx"].get<double>();
  p.camera.cy = cam["cy"].get<double>();
  p.depth_scale = cam["scale"].get<double>();
  if (Status s = p.camera.validate()) return bad(s->detail);
  if (!(p.depth_scale > 0.0)) return bad("camera.scale must be > 0");
  return p;
}

Result<CamParams> read_cam_params(fs::path scene) {
  if (scene.filename().empty()) scene = scene.parent_path();  // "scene/" names the same folder
  std::error_code ec;
  for (const fs::path& dir : {scene, scene.parent_path()}) {
    const fs::path path = dir / "cam_params.json";
    if (!fs::exists(path, ec)) continue;
    auto text = read_file_text(path);
    if (!text) return text.error();
    return parse_cam_params(path, *text);
  }
  return Error{ErrorCode::kMissingFile,
               (scene / "cam_params.json").string() + ": no such file (nor in the parent folder)"};
}

Result<std::vector<SE3>> read_trajectory(const fs::path& path) {
  auto text = read_file_text(path);
  if (!text) return text.error();
  std::vector<SE3> poses;
  std::istringstream in(*text);
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    std::istringstream words(line);
    std::vector<double> v;
    for (double x; words >> x;) v.push_back(x);
    if (v.empty() && words.eof()) continue;  // blank line
    if (!words.eof() || v.size() != kMatrixEntries) {
      return Error{ErrorCode::kParseError, path.string() + ": line " + std::to_string(line_no) +
                                               ": expected 16 numbers (4x4 row-major)"};
    }
    using RowMajor4d = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;
    poses.emplace_back(Eigen::Matrix4d(Eigen::Map<const RowMajor4d>(v.data())));
  }
  return poses;
}

std::string numbered(const char* prefix, size_t index, const char* ext) {
  char digits[32];
  std::snprintf(digits, sizeof(digits), "%0*zu", kIndexDigits, index);
  return std::string(prefix) + digits + ext;
}

}  // namespace

Status ReplicaConfig::validate() const {
  if (path.empty()) return Error{ErrorCode::kInvalidArgument, "replica.path must be set"};
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    return Error{ErrorCode::kInvalidArgument,
                 "replica.rate_hz must be > 0, got " + std::to_string(rate_hz)};
  }
  return std::nullopt;
}

Result<std::unique_ptr<ReplicaSource>> ReplicaSource::open(const ReplicaConfig& config) {
  if (Status s = config.validate()) return *s;
  std::error_code ec;
  if (!fs::is_directory(config.path, ec)) {
    return Error{ErrorCode::kMissingFile, config.path.string() + ": no such folder"};
  }
  auto params = read_cam_params(config.path);
  if (!params) return params.error();
  auto poses = read_trajectory(config.path / "traj.txt");
  if (!poses) return poses.error();

  std::unique_ptr<ReplicaSource> src(new ReplicaSource());
  src->results_ = config.path / "results";
  src->T_w_c_ = std::move(*poses);
  src->depth_scale_ = params->depth_scale;
  src->rate_hz_ = config.rate_hz;
  src->info_.name = "replica:" + config.path.string();
  src->info_.camera = params->camera;
  src->info_.num_frames = static_cast<int64_t>(src->T_w_c_.size());
  src->info_.nominal_rate_hz = config.rate_hz;
  src->info_.has_ground_truth = true;
  return src;
}

ReadResult ReplicaSource::next(RgbdFrame& frame) {
  if (next_frame_ >= T_w_c_.size()) return counted(ReadResult::end());
  const size_t index = next_frame_++;
  const PinholeCamera& camera = info_.camera;
  const cv::Size size(camera.width, camera.height);
  if (Status s = loader_.load_color(results_ / numbered("frame", index, ".jpg"), size, frame.rgb)) {
    return counted(ReadResult::skipped(*s));
  }
  if (Status s = loader_.load_depth(results_ / numbered("depth", index, ".png"), size, depth_scale_,
                                    frame.depth_m)) {
    return counted(ReadResult::skipped(*s));
  }
  frame.mask.release();
  frame.index = static_cast<int64_t>(index);
  frame.t_s = static_cast<double>(index) / rate_hz_;
  frame.camera = camera;
  frame.T_w_c_gt = T_w_c_[index];
  return counted(ReadResult::frame());
}

}  // namespace splatmap
