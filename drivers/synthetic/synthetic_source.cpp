#include "drivers/synthetic/synthetic_source.hpp"

#include "core/common/check.hpp"
#include "drivers/synthetic/motion.hpp"
#include "drivers/synthetic/sensor_noise.hpp"

namespace splatmap {
namespace {

const SyntheticConfig& checked(const SyntheticConfig& config) {
  SPLATMAP_CHECK(!config.validate(), "SyntheticSource needs a valid SyntheticConfig (validate())");
  return config;
}

}  // namespace

SyntheticSource::SyntheticSource(const SyntheticConfig& config)
    : config_(checked(config)),
      scene_(synthetic::make_room_scene(config.seed)),
      caster_(config.camera, config.num_threads) {
  info_.name = "synthetic";
  info_.camera = config.camera;
  info_.num_frames = config.num_frames - config.first_frame;
  next_index_ = config.first_frame;
  info_.nominal_rate_hz = config.rate_hz;
  info_.has_ground_truth = true;
}

ReadResult SyntheticSource::next(RgbdFrame& frame) {
  if (next_index_ >= config_.num_frames) return counted(ReadResult::end());
  const double t_s = static_cast<double>(next_index_) / config_.rate_hz;
  if (config_.depth_noise) {
    render_frame(pose_at(t_s), t_s, frame, &cos_incidence_);
    frame.depth_m.copyTo(clean_depth_m_);
    synthetic::apply_sensor_noise(config_, next_index_, clean_depth_m_, cos_incidence_,
                                  frame.depth_m, frame.rgb);
  } else {
    render_frame(pose_at(t_s), t_s, frame, nullptr);
  }
  frame.index = next_index_++;
  return counted(ReadResult::frame());
}

void SyntheticSource::render(const SE3& T_w_c, double t_s, RgbdFrame& out) const {
  render_frame(T_w_c, t_s, out, nullptr);
}

void SyntheticSource::render_frame(const SE3& T_w_c, double t_s, RgbdFrame& out,
                                   cv::Mat* cos_incidence) const {
  synthetic::RenderExtras extras;
  extras.cos_incidence = cos_incidence;
  std::optional<Eigen::Vector3d> person_offset_w;
  if (config_.moving_object) {
    person_offset_w = person_center_at(t_s) - scene_.person.center_w;
    extras.mask = &out.mask;
  } else {
    out.mask.release();
  }
  caster_.render(scene_, T_w_c, person_offset_w, out.rgb, out.depth_m, extras);
  out.t_s = t_s;
  out.camera = config_.camera;
  out.T_w_c_gt = T_w_c;
}

SE3 SyntheticSource::pose_at(double t_s) { return synthetic::camera_pose_at(t_s); }

Eigen::Vector3d SyntheticSource::person_center_at(double t_s) const {
  const Eigen::Vector3d& rest = scene_.person.center_w;
  return rest + (config_.person_approach ? synthetic::person_approach_offset_at(t_s, rest)
                                         : synthetic::person_offset_at(t_s));
}

}  // namespace splatmap
