#include "core/mapping/depth_seeding.hpp"

#include <cmath>
#include <string>

namespace splatmap {

Status DepthSeedingConfig::validate() const {
  auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, m}; };
  if (pixel_stride < 1) {
    return bad("seeding.pixel_stride must be >= 1, got " + std::to_string(pixel_stride));
  }
  if (!(min_depth_m >= 0.0) || !(max_depth_m > min_depth_m)) {
    return bad("seeding.min_depth_m must be >= 0 and < seeding.max_depth_m");
  }
  if (!(scale_factor > 0.0)) return bad("seeding.scale_factor must be > 0");
  if (!(initial_opacity > 0.0 && initial_opacity < 1.0)) {
    return bad("seeding.initial_opacity must be in (0, 1), got " + std::to_string(initial_opacity));
  }
  return std::nullopt;
}

int64_t seed_gaussians_from_depth(const RgbdFrame& frame, const SE3& T_w_c,
                                  const DepthSeedingConfig& config, int64_t frame_index,
                                  GaussianMap& map, const cv::Mat& skip) {
  SPLATMAP_CHECK(!config.validate(), "seed_gaussians_from_depth: invalid config");
  SPLATMAP_CHECK(!validate_frame(frame), "seed_gaussians_from_depth: invalid frame");
  const PinholeCamera& cam = frame.camera;
  const int stride = config.pixel_stride;
  // Grid spacing on a fronto-parallel surface at depth z is stride * z / f.
  const double spacing_per_m = stride / (0.5 * (cam.fx + cam.fy));
  GaussianParams g;
  g.sh_rest.assign(map.sh_rest_stride(), 0.0f);
  g.opacity_logit = logit(static_cast<float>(config.initial_opacity));
  const size_t before = map.size();
  for (int v = stride / 2; v < frame.height(); v += stride) {
    const float* depth_row = frame.depth_m.ptr<float>(v);
    const cv::Vec3b* rgb_row = frame.rgb.ptr<cv::Vec3b>(v);
    const uint8_t* mask_row = frame.mask.empty() ? nullptr : frame.mask.ptr<uint8_t>(v);
    const uint8_t* skip_row = skip.empty() ? nullptr : skip.ptr<uint8_t>(v);
    for (int u = stride / 2; u < frame.width(); u += stride) {
      const double z = depth_row[u];
      if (!(z >= config.min_depth_m && z <= config.max_depth_m)) continue;  // also rejects NaN
      if ((mask_row && mask_row[u]) || (skip_row && skip_row[u])) continue;
      g.mean = (T_w_c * cam.backproject(u, v, z)).cast<float>();
      g.log_scale.setConstant(
          static_cast<float>(std::log(config.scale_factor * spacing_per_m * z)));
      for (int c = 0; c < 3; ++c) g.sh_dc[c] = rgb_to_sh_dc(rgb_row[u][c] / 255.0f);
      map.push_back(g);
      map.stats().created_frame.back() = frame_index;
    }
  }
  return static_cast<int64_t>(map.size() - before);
}

}  // namespace splatmap
