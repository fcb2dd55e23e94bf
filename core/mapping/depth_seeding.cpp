#include "core/mapping/depth_seeding.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/map/covariance_factor.hpp"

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
  if (!(thickness_ratio > 0.0 && thickness_ratio <= 1.0)) {
    return bad("seeding.thickness_ratio must be in (0, 1]");
  }
  if (!(edge_jump > 0.0)) return bad("seeding.edge_jump must be > 0");
  if (!(max_slope > 0.0)) return bad("seeding.max_slope must be > 0");
  return std::nullopt;
}

namespace {

/// dz per pixel along one image axis at a pixel of depth z from the depths z_minus, z_plus
/// `step` pixels before and after (0 = invalid): central where both are on the same surface,
/// one-sided where one is, 0 (fronto-parallel) where none is. Capped at +-max_dz.
double depth_slope(double z, double z_minus, double z_plus, int step, double edge_jump,
                   double max_dz) {
  const auto same = [&](double zn) { return zn > 0.0 && std::abs(zn - z) <= edge_jump * z; };
  double dz = 0.0;
  if (same(z_minus) && same(z_plus)) {
    dz = (z_plus - z_minus) / (2.0 * step);
  } else if (same(z_plus)) {
    dz = (z_plus - z) / step;
  } else if (same(z_minus)) {
    dz = (z - z_minus) / step;
  }
  return std::clamp(dz, -max_dz, max_dz);
}

/// Depth at (u, v), 0 outside the image or where invalid or out of range.
double depth_at(const cv::Mat& depth, int u, int v, const DepthSeedingConfig& c) {
  if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return 0.0;
  const double z = depth.at<float>(v, u);
  return (z >= c.min_depth_m && z <= c.max_depth_m) ? z : 0.0;
}

/// Camera-frame covariance of a surfel at pixel (u, v), depth z (header comment).
Eigen::Matrix3d surfel_covariance(const RgbdFrame& f, int u, int v, double z,
                                  const DepthSeedingConfig& c) {
  const PinholeCamera& cam = f.camera;
  const int s = c.pixel_stride;
  const double f_mean = 0.5 * (cam.fx + cam.fy);
  const double max_dz = c.max_slope * z / f_mean;
  const double dz_du = depth_slope(z, depth_at(f.depth_m, u - s, v, c),
                                   depth_at(f.depth_m, u + s, v, c), s, c.edge_jump, max_dz);
  const double dz_dv = depth_slope(z, depth_at(f.depth_m, u, v - s, c),
                                   depth_at(f.depth_m, u, v + s, c), s, c.edge_jump, max_dz);
  // P = z r with r = ((u - cx) / fx, (v - cy) / fy, 1): dP/du = z / fx e_x + dz/du r.
  const Eigen::Vector3d r((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  const Eigen::Vector3d t_u = Eigen::Vector3d(z / cam.fx, 0.0, 0.0) + dz_du * r;
  const Eigen::Vector3d t_v = Eigen::Vector3d(0.0, z / cam.fy, 0.0) + dz_dv * r;
  const Eigen::Vector3d n = t_u.cross(t_v).normalized();
  const double sigma_px = c.scale_factor * s;
  const double sigma_n = c.thickness_ratio * sigma_px * z / f_mean;
  return sigma_px * sigma_px * (t_u * t_u.transpose() + t_v * t_v.transpose()) +
         sigma_n * sigma_n * n * n.transpose();
}

}  // namespace

int64_t seed_gaussians_from_depth(const RgbdFrame& frame, const SE3& T_w_c,
                                  const DepthSeedingConfig& config, int64_t frame_index,
                                  GaussianMap& map, const cv::Mat& skip) {
  SPLATMAP_CHECK(!config.validate(), "seed_gaussians_from_depth: invalid config");
  SPLATMAP_CHECK(!validate_frame(frame), "seed_gaussians_from_depth: invalid frame");
  const PinholeCamera& cam = frame.camera;
  const int stride = config.pixel_stride;
  // Grid spacing on a fronto-parallel surface at depth z is stride * z / f.
  const double spacing_per_m = stride / (0.5 * (cam.fx + cam.fy));
  const Eigen::Matrix3d R_w_c = T_w_c.rotation_matrix();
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
      if (config.surfels) {
        const Eigen::Matrix3d sigma_c = surfel_covariance(frame, u, v, z, config);
        const ScaleRotation sr = factor_covariance(R_w_c * sigma_c * R_w_c.transpose());
        g.log_scale = sr.log_scale;
        g.quat = sr.quat;
      } else {
        g.log_scale.setConstant(
            static_cast<float>(std::log(config.scale_factor * spacing_per_m * z)));
        g.quat = Eigen::Vector4f(1.0f, 0.0f, 0.0f, 0.0f);
      }
      for (int c = 0; c < 3; ++c) g.sh_dc[c] = rgb_to_sh_dc(rgb_row[u][c] / 255.0f);
      map.push_back(g);
      map.stats().created_frame.back() = frame_index;
    }
  }
  return static_cast<int64_t>(map.size() - before);
}

}  // namespace splatmap
