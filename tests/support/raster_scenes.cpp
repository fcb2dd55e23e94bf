#include "tests/support/raster_scenes.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace splatmap::test {
namespace {

/// Focal length of the 640x480 reference camera the room sizes are chosen for, pixels.
constexpr double kRoomFx640 = 525.0;
constexpr int kRoomWidth640 = 640;
/// Support radius ~3.3 sigma at alpha_min 1/255 (sigma including the 0.3 px^2 low-pass): sigma
/// 0.2..0.8 px gives support radii of ~2-4 px (median ~3).
constexpr double kRoomMinSigmaPx = 0.2;
constexpr double kRoomMaxSigmaPx = 0.8;
/// Gaussians are placed on surfaces seen through the image widened by this fraction per side.
constexpr double kRoomViewMargin = 0.05;
/// Scale along the surface normal relative to the in-plane scale.
constexpr double kRoomFlatness = 0.1;
/// Distances used to size the Gaussians (the camera sees surfaces in this range), metres.
constexpr double kRoomMinDist = 0.5;
constexpr double kRoomMaxDist = 5.0;

/// A planar patch: origin + a u + b v for a, b in [0, 1].
struct Quad {
  Eigen::Vector3d origin, u, v;
  Eigen::Vector3d base_rgb;
};

void add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& rgb,
             bool with_bottom, std::vector<Quad>& quads) {
  const Eigen::Vector3d e = hi - lo;
  const Eigen::Vector3d ex(e.x(), 0, 0), ey(0, e.y(), 0), ez(0, 0, e.z());
  quads.push_back({lo, ex, ey, rgb});
  quads.push_back({lo + ez, ex, ey, rgb});
  quads.push_back({lo, ey, ez, rgb});
  quads.push_back({lo + ex, ey, ez, rgb});
  quads.push_back({lo, ex, ez, rgb});  // y = lo.y: the top (y points down)
  if (with_bottom) quads.push_back({lo + ey, ex, ez, rgb});
}

std::vector<Quad> room_quads() {
  std::vector<Quad> q;
  // Room x in [-2.5, 2.5], y in [-1.3, 1.4] (y down, floor at +1.4), z in [-1, 4.5].
  add_box({-2.5, -1.3, -1.0}, {2.5, 1.4, 4.5}, {0.7, 0.65, 0.6}, true, q);
  add_box({-1.2, 0.6, 1.0}, {-0.4, 1.4, 1.8}, {0.8, 0.3, 0.2}, false, q);
  add_box({0.4, 0.7, 2.4}, {1.4, 1.4, 3.4}, {0.2, 0.4, 0.8}, false, q);
  add_box({0.2, 0.5, 0.6}, {0.8, 1.4, 1.0}, {0.3, 0.7, 0.3}, false, q);
  return q;
}

Eigen::Vector4f to_wxyz(const Eigen::Quaterniond& q) {
  return Eigen::Vector4f(static_cast<float>(q.w()), static_cast<float>(q.x()),
                         static_cast<float>(q.y()), static_cast<float>(q.z()));
}

Eigen::Vector3f rgb_to_dc(const Eigen::Vector3d& rgb) {
  return Eigen::Vector3f(rgb_to_sh_dc(static_cast<float>(rgb.x())),
                         rgb_to_sh_dc(static_cast<float>(rgb.y())),
                         rgb_to_sh_dc(static_cast<float>(rgb.z())));
}

/// Nearest quad hit by the ray cam_center + t * dir (t > 0); returns false if none.
bool cast_ray(const std::vector<Quad>& quads, const Eigen::Vector3d& cam_center,
              const Eigen::Vector3d& dir, Eigen::Vector3d& hit, const Quad*& hit_quad) {
  double best_t = std::numeric_limits<double>::infinity();
  for (const Quad& q : quads) {
    const Eigen::Vector3d n = q.u.cross(q.v);
    const double denom = n.dot(dir);
    if (std::abs(denom) < 1e-12) continue;
    const double t = n.dot(q.origin - cam_center) / denom;
    if (!(t > 0.0 && t < best_t)) continue;
    const Eigen::Vector3d rel = cam_center + t * dir - q.origin;
    const double a = rel.dot(q.u) / q.u.squaredNorm();
    const double b = rel.dot(q.v) / q.v.squaredNorm();
    if (a < 0.0 || a > 1.0 || b < 0.0 || b > 1.0) continue;
    best_t = t;
    hit = cam_center + t * dir;
    hit_quad = &q;
  }
  return hit_quad != nullptr;
}

GaussianParams room_gaussian(const Quad& quad, const Eigen::Vector3d& mean,
                             const Eigen::Vector3d& cam_center, double fx_640, std::mt19937& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  GaussianParams p;
  const Eigen::Vector3d n = quad.u.cross(quad.v).normalized();
  const double angle = 2.0 * M_PI * u01(rng);
  const Eigen::Vector3d t1 =
      (std::cos(angle) * quad.u.normalized() + std::sin(angle) * quad.v.normalized()).normalized();
  Eigen::Matrix3d R;
  R << t1, n.cross(t1), n;
  const double dist = std::clamp((mean - cam_center).norm(), kRoomMinDist, kRoomMaxDist);
  const double sigma_px = kRoomMinSigmaPx + (kRoomMaxSigmaPx - kRoomMinSigmaPx) * u01(rng);
  const double s = sigma_px * dist / fx_640;
  const double aniso = 1.0 + u01(rng);
  p.mean = mean.cast<float>();
  p.log_scale =
      Eigen::Vector3d(std::log(s * aniso), std::log(s), std::log(s * kRoomFlatness)).cast<float>();
  p.quat = to_wxyz(Eigen::Quaterniond(R));
  p.opacity_logit = logit(static_cast<float>(0.5 + 0.49 * u01(rng)));
  const Eigen::Vector3d noise(u01(rng), u01(rng), u01(rng));
  p.sh_dc = rgb_to_dc((0.8 * quad.base_rgb + 0.2 * noise).cwiseMin(1.0));
  return p;
}

}  // namespace

PinholeCamera centered_camera(int width, int height, double fx_px) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = fx_px;
  c.fy = fx_px;
  c.cx = 0.5 * width - 0.5;
  c.cy = 0.5 * height - 0.5;
  return c;
}

RasterScene make_random_scene(const RandomSceneOptions& o, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  RasterScene scene{GaussianMap(0), centered_camera(o.width, o.height, o.fx_px), SE3()};
  Vector6d xi;
  for (int k = 0; k < 6; ++k) xi[k] = (k < 3 ? 0.5 : 0.3) * gauss(rng);
  scene.T_c_w = SE3::exp(xi);
  const SE3 T_w_c = scene.T_c_w.inverse();
  const double log_lo = std::log(o.min_scale_m), log_hi = std::log(o.max_scale_m);
  for (int i = 0; i < o.num_gaussians; ++i) {
    GaussianParams p;
    const double u = (-0.1 + 1.2 * u01(rng)) * o.width;
    const double v = (-0.1 + 1.2 * u01(rng)) * o.height;
    const double z = o.min_depth_m + (o.max_depth_m - o.min_depth_m) * u01(rng);
    p.mean = (T_w_c * scene.camera.backproject(u, v, z)).cast<float>();
    for (int k = 0; k < 3; ++k) {
      p.log_scale[k] = static_cast<float>(log_lo + (log_hi - log_lo) * u01(rng));
    }
    Eigen::Vector4d q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    q *= (0.5 + 1.5 * u01(rng)) / q.norm();  // unnormalised on purpose
    p.quat = q.cast<float>();
    p.opacity_logit = static_cast<float>(-1.5 + 4.5 * u01(rng));
    p.sh_dc = rgb_to_dc(
        Eigen::Vector3d(-0.15 + 1.25 * u01(rng), -0.15 + 1.25 * u01(rng), -0.15 + 1.25 * u01(rng)));
    scene.map.push_back(p);
  }
  return scene;
}

RasterScene make_room_scene(int num_gaussians, int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  const double fx = kRoomFx640 * width / kRoomWidth640;
  RasterScene scene{GaussianMap(0), centered_camera(width, height, fx), SE3()};
  // Camera at (0.2, 0, 0) looking along +z, pitched down and turned slightly.
  const Eigen::Vector3d center(0.2, 0.0, 0.0);
  const Eigen::Quaterniond R_w_c(Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()));
  scene.T_c_w = SE3(R_w_c, center).inverse();

  // Every Gaussian lies on a surface the camera sees (a map rendered from a pose inside it): cast
  // rays through random pixels (a margin beyond the image included) and take the nearest hit.
  const std::vector<Quad> quads = room_quads();
  const SE3 T_w_c = scene.T_c_w.inverse();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  scene.map.reserve(static_cast<size_t>(num_gaussians));
  while (scene.map.size() < static_cast<size_t>(num_gaussians)) {
    const double u = (-kRoomViewMargin + (1.0 + 2.0 * kRoomViewMargin) * u01(rng)) * width;
    const double v = (-kRoomViewMargin + (1.0 + 2.0 * kRoomViewMargin) * u01(rng)) * height;
    const Eigen::Vector3d dir = T_w_c.rotation() * scene.camera.backproject(u, v, 1.0);
    Eigen::Vector3d hit = Eigen::Vector3d::Zero();
    const Quad* quad = nullptr;
    if (!cast_ray(quads, center, dir, hit, quad)) continue;
    scene.map.push_back(room_gaussian(*quad, hit, center, kRoomFx640, rng));
  }
  return scene;
}

}  // namespace splatmap::test
