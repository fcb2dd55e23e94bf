#include "tests/support/reference_renderer.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/raster/projection.hpp"

namespace splatmap::test {
namespace {

/// Relative distance to a threshold below which a float implementation may decide differently.
constexpr double kAmbiguityRel = 1e-4;
/// Relative depth difference below which float depth ordering of two Gaussians is ambiguous.
constexpr double kDepthTieRel = 1e-5;
/// Extra margin (in exponent units) of the exact pre-test that skips exp() far outside support.
constexpr double kPretestMargin = 1.0;

constexpr uint32_t kClampX = 1u, kClampY = 2u, kClampColor0 = 4u, kClampSlopeX = 32u,
                   kClampSlopeY = 64u;

uint64_t mix(uint64_t h, uint64_t v) {
  constexpr uint64_t kFnvPrime = 1099511628211ull;
  for (int b = 0; b < 8; ++b) h = (h ^ ((v >> (8 * b)) & 0xffu)) * kFnvPrime;
  return h;
}

double clamp_ratio(double r, double lim, uint32_t flag, uint32_t& flags) {
  if (r < -lim || r > lim) flags |= flag;
  return std::clamp(r, -lim, lim);
}

struct PixelResult {
  Eigen::Vector3d color = Eigen::Vector3d::Zero();
  double depth = 0.0;
  double transmittance = 1.0;
  bool ambiguous = false;
  uint64_t hash = 0;
};

bool near(double value, double threshold) {
  return std::abs(value - threshold) <= kAmbiguityRel * std::abs(threshold);
}

// Composites one pixel over the Gaussians in `order` (increasing depth, ties by index).
PixelResult render_pixel(const std::vector<RefProjected>& proj, const std::vector<int32_t>& order,
                         const std::vector<double>& log_ratio, double px, double py,
                         const raster::RasterConfig& cfg, RefOutput& out) {
  PixelResult r;
  double last_depth = -1.0;
  for (const int32_t n : order) {
    const RefProjected& p = proj[n];
    const Eigen::Vector2d d(px - p.mean2d.x(), py - p.mean2d.y());
    const double power = 0.5 * d.dot(p.conic * d);
    if (power > log_ratio[n] + kPretestMargin) continue;  // alpha far below alpha_min
    double alpha = p.opacity * std::exp(-power);
    if (near(alpha, cfg.alpha_min)) r.ambiguous = true;
    if (alpha < cfg.alpha_min) continue;
    r.hash = mix(r.hash, static_cast<uint64_t>(n));
    if (alpha > cfg.alpha_max) r.hash = mix(r.hash, 0xa1);
    alpha = std::min(alpha, static_cast<double>(cfg.alpha_max));
    if (std::abs(p.depth_m - last_depth) <= kDepthTieRel * p.depth_m) r.ambiguous = true;
    last_depth = p.depth_m;
    const double next_t = r.transmittance * (1.0 - alpha);
    if (near(next_t, cfg.transmittance_min)) r.ambiguous = true;
    if (next_t < cfg.transmittance_min) {
      r.hash = mix(r.hash, 0x5709);
      break;
    }
    const double w = alpha * r.transmittance;
    r.color += w * p.color;
    r.depth += w * (p.depth_m + p.depth_slope.dot(d));
    out.contribution[n] += w;
    out.visible[n] = 1;
    r.transmittance = next_t;
  }
  return r;
}

// Blend::kSurface at one pixel (rasterizer.hpp), over the Gaussians in `order`.
PixelResult render_pixel_surface(const std::vector<RefProjected>& proj,
                                 const std::vector<int32_t>& order,
                                 const std::vector<double>& log_ratio, double px, double py,
                                 const raster::RasterConfig& cfg, RefOutput& out) {
  PixelResult r;
  const double solid_alpha = raster::kSurfaceSolidAlpha;
  const auto band = [](double z) {
    return std::max(static_cast<double>(raster::kSurfaceBandMinM),
                    static_cast<double>(raster::kSurfaceBandRel) * z);
  };
  bool none = true, solid = false;
  double zs = 0.0, w_sum = 0.0, z_sum = 0.0, last_depth = -1.0;
  Eigen::Vector3d c_sum = Eigen::Vector3d::Zero();
  for (const int32_t n : order) {
    const RefProjected& p = proj[n];
    const Eigen::Vector2d d(px - p.mean2d.x(), py - p.mean2d.y());
    const double power = 0.5 * d.dot(p.conic * d);
    if (power > log_ratio[n] + kPretestMargin) continue;
    double alpha = p.opacity * std::exp(-power);
    if (near(alpha, cfg.alpha_min)) r.ambiguous = true;
    if (alpha < cfg.alpha_min) continue;
    if (alpha > cfg.alpha_max) r.hash = mix(r.hash, 0xa1);
    alpha = std::min(alpha, static_cast<double>(cfg.alpha_max));
    if (std::abs(p.depth_m - last_depth) <= kDepthTieRel * p.depth_m) r.ambiguous = true;
    last_depth = p.depth_m;
    const double z = p.depth_m + p.depth_slope.dot(d);
    const bool strong = alpha >= solid_alpha;
    if (near(alpha, solid_alpha)) r.ambiguous = true;
    bool front = none, behind = false;
    if (!none) {
      const double b = band(zs);
      if (near(z, zs - b) || near(z, zs + b)) r.ambiguous = true;
      front = z < zs - b;
      behind = z > zs + b;
    }
    const bool restart = (front && (strong || none)) || (behind && strong && !solid);
    if (restart) {
      r.hash = mix(r.hash, 0x5e7 ^ static_cast<uint64_t>(n));
      none = false;
      solid = false;
      zs = z;
      w_sum = z_sum = 0.0;
      c_sum.setZero();
      r.transmittance = 1.0;
    }
    if (restart || (!front && !behind)) {
      r.hash = mix(r.hash, static_cast<uint64_t>(n));
      solid = solid || strong;
      w_sum += alpha;
      c_sum += alpha * p.color;
      z_sum += alpha * z;
      r.transmittance *= 1.0 - alpha;
      out.contribution[n] += alpha;
      out.visible[n] = 1;
    }
    // Done once solid and a Gaussian at the pixel lies, even at its nearest per-pixel depth over
    // its support, behind the band.
    const double z_near =
        p.depth_m - (std::abs(p.depth_slope.x()) + std::abs(p.depth_slope.y())) * p.radius_px;
    if (solid && near(z_near, zs + band(zs))) r.ambiguous = true;
    if (solid && z_near > zs + band(zs)) break;
  }
  if (w_sum > 0.0) {
    const double o = 1.0 - r.transmittance;
    r.color = c_sum * (o / w_sum);
    r.depth = z_sum * (o / w_sum);
  }
  return r;
}

std::vector<int32_t> all_indices(size_t n) {
  std::vector<int32_t> v(n);
  std::iota(v.begin(), v.end(), 0);
  return v;
}

RefOutput empty_output(int w, int h, size_t n) {
  const size_t np = static_cast<size_t>(w) * h;
  RefOutput out;
  out.width = w;
  out.height = h;
  out.color.assign(3 * np, 0.0);
  out.depth.assign(np, 0.0);
  out.alpha.assign(np, 0.0);
  out.final_transmittance.assign(np, 0.0);
  out.rendered.assign(np, 0);
  out.ambiguous.assign(np, 0);
  out.visible.assign(n, 0);
  out.contribution.assign(n, 0.0);
  out.radius_px.assign(n, 0.0);
  return out;
}

/// Projected Gaussians and the valid ones in increasing depth (ties: lower index first).
struct DepthOrder {
  std::vector<RefProjected> proj;  // [N]
  std::vector<double> log_ratio;   // [N] ln(o / alpha_min): the support is power <= this
  std::vector<int32_t> order;
  uint64_t hash = 0;
};

DepthOrder project_and_sort(const RefGaussians& g, const RefView& view,
                            const raster::RasterConfig& config, const RefSubset& subset,
                            RefOutput& out) {
  DepthOrder d;
  d.proj.resize(g.size());
  d.log_ratio.assign(g.size(), 0.0);
  const std::vector<int32_t> ids =
      subset.gaussian_ids.empty() ? all_indices(g.size()) : subset.gaussian_ids;
  for (const int32_t i : ids) {
    RefProjected& p = d.proj[i];
    p = reference_project(g, static_cast<size_t>(i), view, config);
    d.hash = mix(d.hash, (static_cast<uint64_t>(i) << 8) | p.kink_flags | (p.valid << 7));
    if (!p.valid) continue;
    d.log_ratio[i] = std::log(p.opacity / config.alpha_min);
    out.radius_px[i] = p.radius_px;
    d.order.push_back(i);
  }
  std::sort(d.order.begin(), d.order.end(), [&](int32_t a, int32_t b) {
    const double za = d.proj[a].depth_m, zb = d.proj[b].depth_m;
    return za != zb ? za < zb : a < b;
  });
  return d;
}

}  // namespace

RefGaussians RefGaussians::from_map(const GaussianMap& map) {
  const auto to_d = [](std::span<const float> s) {
    return std::vector<double>(s.begin(), s.end());
  };
  return {to_d(map.means()), to_d(map.log_scales()), to_d(map.quats()), to_d(map.opacity_logits()),
          to_d(map.sh_dc())};
}

RefProjected reference_project(const RefGaussians& g, size_t i, const RefView& view,
                               const raster::RasterConfig& config) {
  RefProjected p;
  const PinholeCamera& cam = view.camera;
  const Eigen::Vector3d mean(g.means[3 * i], g.means[3 * i + 1], g.means[3 * i + 2]);
  const Eigen::Vector3d p_c = view.T_c_w * mean;
  if (p_c.z() < config.near_m) return p;
  const double opacity = 1.0 / (1.0 + std::exp(-g.opacity_logits[i]));
  if (opacity < config.alpha_min) return p;
  Eigen::Quaterniond q(g.quats[4 * i], g.quats[4 * i + 1], g.quats[4 * i + 2], g.quats[4 * i + 3]);
  q.normalize();
  const Eigen::Vector3d scale(std::exp(g.log_scales[3 * i]), std::exp(g.log_scales[3 * i + 1]),
                              std::exp(g.log_scales[3 * i + 2]));
  const Eigen::Matrix3d M = q.toRotationMatrix() * scale.asDiagonal();
  const Eigen::Matrix3d sigma = M * M.transpose();

  const double z = p_c.z();
  const double lim_x = static_cast<double>(raster::kFrustumClamp) * 0.5 * cam.width / cam.fx;
  const double lim_y = static_cast<double>(raster::kFrustumClamp) * 0.5 * cam.height / cam.fy;
  const double tx = clamp_ratio(p_c.x() / z, lim_x, kClampX, p.kink_flags);
  const double ty = clamp_ratio(p_c.y() / z, lim_y, kClampY, p.kink_flags);
  Eigen::Matrix<double, 2, 3> J;
  J << cam.fx / z, 0.0, -cam.fx * tx / z, 0.0, cam.fy / z, -cam.fy * ty / z;
  const Eigen::Matrix<double, 2, 3> JW = J * view.T_c_w.rotation_matrix();
  p.cov2d = JW * sigma * JW.transpose() +
            static_cast<double>(config.low_pass_px2) * Eigen::Matrix2d::Identity();
  if (p.cov2d.determinant() <= 0.0) return p;
  p.conic = p.cov2d.inverse();
  p.mean2d = {cam.fx * p_c.x() / z + cam.cx, cam.fy * p_c.y() / z + cam.cy};
  p.depth_m = z;
  // Depth of maximum response along the ray r = (x', y', 1): t(r) = r^T P p_c / r^T P r with
  // P = Sigma_c^-1; its derivative at r = p_c / z is -P p_c z^2 / (p_c^T P p_c).
  const Eigen::Matrix3d R_c_w = view.T_c_w.rotation_matrix();
  // P from the factor, R S^-2 R^T: inverting Sigma itself loses the digits of a thin axis.
  const Eigen::Matrix3d R_c = R_c_w * q.toRotationMatrix();
  const Eigen::Matrix3d P =
      R_c * scale.array().square().inverse().matrix().asDiagonal() * R_c.transpose();
  const Eigen::Vector3d Pp = P * p_c;
  const double k = -z * z / p_c.dot(Pp);
  const double lim = raster::kMaxDepthSlope * z;
  p.depth_slope = {clamp_ratio(k * Pp.x() / cam.fx, lim / cam.fx, kClampSlopeX, p.kink_flags),
                   clamp_ratio(k * Pp.y() / cam.fy, lim / cam.fy, kClampSlopeY, p.kink_flags)};
  p.opacity = opacity;
  for (int c = 0; c < 3; ++c) {
    const double raw = 0.5 + static_cast<double>(kShC0) * g.sh_dc[3 * i + c];
    if (raw < 0.0) p.kink_flags |= kClampColor0 << c;
    p.color[c] = std::max(0.0, raw);
  }
  const double lambda_max =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(p.cov2d).eigenvalues().maxCoeff();
  p.radius_px = std::sqrt(2.0 * std::log(opacity / config.alpha_min) * lambda_max);
  p.valid = true;
  return p;
}

RefOutput reference_render(const RefGaussians& g, const RefView& view,
                           const raster::RasterConfig& config, const RefSubset& subset) {
  const int w = view.camera.width, h = view.camera.height;
  const size_t np = static_cast<size_t>(w) * h;
  RefOutput out = empty_output(w, h, g.size());
  DepthOrder sorted = project_and_sort(g, view, config, subset, out);
  uint64_t hash = sorted.hash;
  std::vector<int32_t> pixels = subset.pixel_ids;
  if (pixels.empty()) pixels = all_indices(np);
  for (const int32_t pix : pixels) {
    const PixelResult r = config.blend == raster::Blend::kSurface
                              ? render_pixel_surface(sorted.proj, sorted.order, sorted.log_ratio,
                                                     pix % w, pix / w, config, out)
                              : render_pixel(sorted.proj, sorted.order, sorted.log_ratio, pix % w,
                                             pix / w, config, out);
    const Eigen::Vector3d c = r.color + r.transmittance * view.background;
    for (int k = 0; k < 3; ++k) out.color[3 * pix + k] = c[k];
    out.depth[pix] = r.depth;
    out.alpha[pix] = 1.0 - r.transmittance;
    out.final_transmittance[pix] = r.transmittance;
    out.rendered[pix] = 1;
    out.ambiguous[pix] = r.ambiguous ? 1 : 0;
    hash = mix(hash, r.hash ^ static_cast<uint64_t>(pix));
  }
  out.decision_hash = hash;
  return out;
}

}  // namespace splatmap::test
