#include "drivers/dataset/tum_source.hpp"

#include <algorithm>

#include "drivers/dataset/tum_camera.hpp"
#include "drivers/file_read.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

// TUM depth PNGs hold 5000 units per metre.
constexpr double kTumDepthFactor = 5000.0;
// Ground truth is interpolated only between samples at most this far apart, seconds (TUM mocap
// runs at 100 Hz, so a larger gap means lost tracking).
constexpr double kMaxGroundTruthGapS = 0.1;
// Frame rate reported when the timestamps cannot tell (Kinect v1 rate), Hz.
constexpr double kDefaultRateHz = 30.0;

Error with_path(const fs::path& path, const Error& e) {
  return Error{e.code, path.string() + ": " + e.detail};
}

struct CameraChoice {
  PinholeCamera camera;
  double depth_factor = kTumDepthFactor;
};

// Preset named by a TUM folder name such as rgbd_dataset_freiburg2_desk.
Result<PinholeCamera> preset_from_folder_name(const fs::path& root) {
  const std::string name =
      root.filename().empty() ? root.parent_path().filename().string() : root.filename().string();
  for (const char* fr : {"1", "2", "3"}) {
    if (name.find(std::string("freiburg") + fr) != std::string::npos) {
      return tum_preset_camera(std::string("fr") + fr);
    }
  }
  return Error{ErrorCode::kMissingFile,
               (root / "camera.yaml").string() +
                   ": no such file and the folder name names no freiburg1/2/3 camera; set the "
                   "intrinsics (fr1, fr2, fr3 or fx fy cx cy)"};
}

Result<CameraChoice> choose_camera(const TumConfig& config, const fs::path& root) {
  CameraChoice choice;
  std::optional<double> file_factor;
  const fs::path yaml = root / "camera.yaml";
  std::error_code ec;
  if (config.camera) {
    choice.camera = *config.camera;
  } else if (config.intrinsics != "auto") {
    auto preset = tum_preset_camera(config.intrinsics);
    if (!preset) return preset.error();
    choice.camera = *preset;
  } else if (!fs::exists(yaml, ec)) {
    auto preset = preset_from_folder_name(root);
    if (!preset) return preset.error();
    choice.camera = *preset;
  }
  if (fs::exists(yaml, ec)) {
    auto text = read_file_text(yaml);
    if (!text) return text.error();
    auto file = parse_camera_yaml(*text);
    if (!file) return with_path(root, file.error());
    file_factor = file->depth_factor;
    if (!config.camera && config.intrinsics == "auto") choice.camera = file->camera;
  }
  choice.depth_factor = config.depth_factor.value_or(file_factor.value_or(kTumDepthFactor));
  if (!(choice.depth_factor > 0.0)) {
    return Error{ErrorCode::kInvalidArgument, yaml.string() + ": depth_factor must be > 0"};
  }
  return choice;
}

Result<std::vector<StampedPath>> read_list(const fs::path& path) {
  auto text = read_file_text(path);
  if (!text) return text.error();
  auto list = parse_tum_list(*text);
  if (!list) return with_path(path, list.error());
  return list;
}

Result<std::vector<TumEntry>> read_index(const fs::path& root, double max_dt_s) {
  const fs::path assoc = root / "associations.txt";
  std::error_code ec;
  if (fs::exists(assoc, ec)) {
    auto text = read_file_text(assoc);
    if (!text) return text.error();
    auto entries = parse_tum_associations(*text);
    if (!entries) return with_path(assoc, entries.error());
    return entries;
  }
  auto rgb = read_list(root / "rgb.txt");
  if (!rgb) return rgb.error();
  auto depth = read_list(root / "depth.txt");
  if (!depth) return depth.error();
  return associate_tum(*rgb, std::move(*depth), max_dt_s);
}

Result<Trajectory> read_ground_truth(const fs::path& root) {
  const fs::path path = root / "groundtruth.txt";
  std::error_code ec;
  if (!fs::exists(path, ec)) return Trajectory{};
  auto text = read_file_text(path);
  if (!text) return text.error();
  auto traj = parse_tum_trajectory(*text);
  if (!traj) return with_path(path, traj.error());
  std::stable_sort(traj->begin(), traj->end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.t_s < b.t_s; });
  return traj;
}

double estimate_rate_hz(const std::vector<TumEntry>& entries) {
  if (entries.size() < 2) return kDefaultRateHz;
  const double span_s = entries.back().rgb.t_s - entries.front().rgb.t_s;
  return span_s > 0.0 ? static_cast<double>(entries.size() - 1) / span_s : kDefaultRateHz;
}

}  // namespace

Status TumConfig::validate() const {
  auto bad = [](const std::string& what) { return Error{ErrorCode::kInvalidArgument, what}; };
  if (path.empty()) return bad("tum.path must be set");
  if (!(max_dt_s >= 0.0)) return bad("tum.max_dt_s must be >= 0, got " + std::to_string(max_dt_s));
  if (depth_factor && !(*depth_factor > 0.0)) {
    return bad("tum.depth_factor must be > 0, got " + std::to_string(*depth_factor));
  }
  if (camera) return camera->validate();
  return std::nullopt;
}

Result<std::unique_ptr<TumSource>> TumSource::open(const TumConfig& config) {
  if (Status s = config.validate()) return *s;
  std::error_code ec;
  if (!fs::is_directory(config.path, ec)) {
    return Error{ErrorCode::kMissingFile, config.path.string() + ": no such folder"};
  }
  std::unique_ptr<TumSource> src(new TumSource());
  src->root_ = config.path;
  auto camera = choose_camera(config, src->root_);
  if (!camera) return camera.error();
  auto entries = read_index(src->root_, config.max_dt_s);
  if (!entries) return entries.error();
  auto gt = read_ground_truth(src->root_);
  if (!gt) return gt.error();

  src->entries_ = std::move(*entries);
  src->ground_truth_ = std::move(*gt);
  src->depth_factor_ = camera->depth_factor;
  src->file_camera_ = camera->camera;
  src->has_masks_ = fs::is_directory(src->root_ / "mask", ec);
  SourceInfo& info = src->info_;
  info.camera = src->file_camera_;
  if (config.undistort && src->file_camera_.has_distortion()) {
    src->undistorter_.emplace(src->file_camera_);
    info.camera = src->undistorter_->output_camera();
  }
  info.name = "tum:" + config.path.string();
  info.num_frames = static_cast<int64_t>(src->entries_.size());
  info.nominal_rate_hz = estimate_rate_hz(src->entries_);
  info.has_ground_truth = !src->ground_truth_.empty();
  return src;
}

ReadResult TumSource::next(RgbdFrame& frame) {
  if (next_entry_ >= entries_.size()) return counted(ReadResult::end());
  const size_t index = next_entry_++;
  const TumEntry& entry = entries_[index];
  const std::string rgb_name = (root_ / entry.rgb.path).string();
  if (last_t_s_ && !(entry.rgb.t_s > *last_t_s_)) {
    return counted(
        ReadResult::skipped({ErrorCode::kNonMonotonicTime,
                             rgb_name + ": timestamp " + std::to_string(entry.rgb.t_s) +
                                 " not after the previous frame's " + std::to_string(*last_t_s_)}));
  }
  if (!entry.depth) {
    return counted(ReadResult::skipped(
        {ErrorCode::kMissingDepth, rgb_name + ": no depth frame within max_dt_s"}));
  }
  if (Status s = load_images(entry, frame)) return counted(ReadResult::skipped(*s));

  frame.index = static_cast<int64_t>(index);
  frame.t_s = entry.rgb.t_s;
  frame.camera = info_.camera;
  frame.T_w_c_gt.reset();
  if (!ground_truth_.empty()) {
    auto pose = interpolate_pose(ground_truth_, entry.rgb.t_s, kMaxGroundTruthGapS);
    if (pose) frame.T_w_c_gt = *pose;
  }
  last_t_s_ = entry.rgb.t_s;
  return counted(ReadResult::frame());
}

Status TumSource::load_images(const TumEntry& entry, RgbdFrame& frame) {
  const cv::Size size(file_camera_.width, file_camera_.height);
  const bool undistort = undistorter_.has_value();
  cv::Mat& rgb = undistort ? rgb_raw_ : frame.rgb;
  cv::Mat& depth = undistort ? depth_raw_ : frame.depth_m;
  cv::Mat& mask = undistort ? mask_raw_ : frame.mask;
  if (Status s = loader_.load_color(root_ / entry.rgb.path, size, rgb)) return s;
  if (Status s = loader_.load_depth(root_ / entry.depth->path, size, depth_factor_, depth)) {
    return s;
  }
  if (has_masks_) {
    const fs::path mask_path =
        root_ / "mask" / fs::path(entry.rgb.path).filename().replace_extension(".png");
    if (Status s = loader_.load_mask(mask_path, size, mask)) return s;
  } else {
    frame.mask.release();
  }
  if (undistort) {
    undistorter_->undistort_color(rgb_raw_, frame.rgb);
    undistorter_->undistort_depth(depth_raw_, frame.depth_m);
    if (has_masks_) undistorter_->undistort_depth(mask_raw_, frame.mask);
    undistorter_->no_data().copyTo(frame.no_data);
  } else {
    frame.no_data.release();
  }
  return std::nullopt;
}

}  // namespace splatmap
