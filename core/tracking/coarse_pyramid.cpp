#include "core/tracking/coarse_pyramid.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/common/check.hpp"

namespace splatmap::coarse {

namespace {

void check_downsample_input(const cv::Mat& in) {
  SPLATMAP_CHECK(in.type() == CV_32FC1, "coarse pyramid: images must be CV_32FC1");
  SPLATMAP_CHECK(in.cols >= 2 && in.rows >= 2, "coarse pyramid: image too small to halve");
}

/// Calls out(x, y) = fn(a, b, c, d) over the 2x2 blocks (a b / c d) of `in`.
template <class Fn>
void downsample_blocks(const cv::Mat& in, cv::Mat& out, Fn&& fn) {
  check_downsample_input(in);
  const int w = in.cols / 2;
  const int h = in.rows / 2;
  out.create(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y) {
    const float* r0 = in.ptr<float>(2 * y);
    const float* r1 = in.ptr<float>(2 * y + 1);
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      dst[x] = fn(r0[2 * x], r0[2 * x + 1], r1[2 * x], r1[2 * x + 1]);
    }
  }
}

}  // namespace

void downsample_average(const cv::Mat& in, cv::Mat& out) {
  downsample_blocks(in, out,
                    [](float a, float b, float c, float d) { return 0.25f * (a + b + c + d); });
}

void downsample_depth(const cv::Mat& in, float max_spread_m, cv::Mat& out) {
  downsample_blocks(in, out, [max_spread_m](float a, float b, float c, float d) {
    float sum = 0.0f;
    float lo = 0.0f;
    float hi = 0.0f;
    int n = 0;
    for (const float z : {a, b, c, d}) {
      if (!(z > 0.0f)) continue;  // also rejects NaN
      lo = n == 0 ? z : std::min(lo, z);
      hi = n == 0 ? z : std::max(hi, z);
      sum += z;
      ++n;
    }
    return (n > 0 && hi - lo <= max_spread_m) ? sum / static_cast<float>(n) : 0.0f;
  });
}

void downsample_min(const cv::Mat& in, cv::Mat& out) {
  downsample_blocks(in, out, [](float a, float b, float c, float d) {
    return std::min(std::min(a, b), std::min(c, d));
  });
}

int collect_frame_points(const cv::Mat& depth_m, const cv::Mat& gray, const cv::Mat& weight,
                         const PinholeCamera& camera, FramePoints& out) {
  SPLATMAP_CHECK(depth_m.cols == camera.width && depth_m.rows == camera.height &&
                     gray.size() == depth_m.size() && weight.size() == depth_m.size(),
                 "collect_frame_points: image sizes differ from the camera's");
  const int w = depth_m.cols;
  const int h = depth_m.rows;
  // Capacity for every pixel plus padding: resize is a no-op at a fixed size.
  const size_t capacity =
      (static_cast<size_t>(w) * h + kPointBlock - 1) / kPointBlock * kPointBlock;
  for (std::vector<float>* v : {&out.x, &out.y, &out.z, &out.gray, &out.gx, &out.gy, &out.weight}) {
    v->resize(capacity);
  }
  const float fx_inv = static_cast<float>(1.0 / camera.fx);
  const float fy_inv = static_cast<float>(1.0 / camera.fy);
  const float cx = static_cast<float>(camera.cx);
  const float cy = static_cast<float>(camera.cy);
  int n = 0;
  for (int y = 0; y < h; ++y) {
    const float* d = depth_m.ptr<float>(y);
    const float* g = gray.ptr<float>(y);
    const float* g_up = gray.ptr<float>(std::max(y - 1, 0));
    const float* g_down = gray.ptr<float>(std::min(y + 1, h - 1));
    const float* wt = weight.ptr<float>(y);
    const float ny = (static_cast<float>(y) - cy) * fy_inv;
    const bool interior_row = y > 0 && y < h - 1;
    for (int x = 0; x < w; ++x) {
      const float z = d[x];
      if (!(z > 0.0f) || !(wt[x] > 0.0f)) continue;  // also rejects NaN
      out.x[n] = (static_cast<float>(x) - cx) * fx_inv * z;
      out.y[n] = ny * z;
      out.z[n] = z;
      out.gray[n] = g[x];
      out.gx[n] = (x > 0 && x < w - 1) ? 0.5f * (g[x + 1] - g[x - 1]) : 0.0f;
      out.gy[n] = interior_row ? 0.5f * (g_down[x] - g_up[x]) : 0.0f;
      out.weight[n] = std::min(wt[x], 1.0f);
      ++n;
    }
  }
  out.count = n;
  for (int i = n; i < out.padded(); ++i) {
    out.x[i] = out.y[i] = out.gray[i] = out.gx[i] = out.gy[i] = out.weight[i] = 0.0f;
    out.z[i] = 1.0f;  // in front of the camera, harmless: weight 0
  }
  return n;
}

namespace {

/// Back-projection of pixel (x, y) at depth z with float intrinsics.
struct Backprojector {
  float fx_inv, fy_inv, cx, cy;
  explicit Backprojector(const PinholeCamera& c)
      : fx_inv(static_cast<float>(1.0 / c.fx)),
        fy_inv(static_cast<float>(1.0 / c.fy)),
        cx(static_cast<float>(c.cx)),
        cy(static_cast<float>(c.cy)) {}
  Eigen::Vector3f operator()(int x, int y, float z) const {
    return {(static_cast<float>(x) - cx) * fx_inv * z, (static_cast<float>(y) - cy) * fy_inv * z,
            z};
  }
};

/// Normal at interior pixel (x, y) from its 4-neighbour depths, or false when undefined.
bool normal_at(const float* row_up, const float* row, const float* row_down, int x, int y,
               const Backprojector& bp, float max_jump, Eigen::Vector3f& n) {
  const float z = row[x];
  const float zl = row[x - 1], zr = row[x + 1], zu = row_up[x], zd = row_down[x];
  for (const float zn : {zl, zr, zu, zd}) {
    if (!(zn > 0.0f) || std::abs(zn - z) > max_jump) return false;
  }
  const Eigen::Vector3f dx = bp(x + 1, y, zr) - bp(x - 1, y, zl);
  const Eigen::Vector3f dy = bp(x, y + 1, zd) - bp(x, y - 1, zu);
  n = dx.cross(dy);
  const float len = n.norm();
  if (!(len > 0.0f)) return false;
  n /= len;
  if (n.dot(bp(x, y, z)) > 0.0f) n = -n;  // towards the camera
  return true;
}

}  // namespace

void build_model_maps(const cv::Mat& depth_m, const cv::Mat& gray, const PinholeCamera& camera,
                      float max_depth_jump_m, std::vector<GeoTexel>& geo,
                      std::vector<PhotoTexel>& photo) {
  const int w = depth_m.cols;
  const int h = depth_m.rows;
  SPLATMAP_CHECK(w == camera.width && h == camera.height && gray.size() == depth_m.size(),
                 "build_model_maps: image sizes differ from the camera's");
  geo.resize(static_cast<size_t>(w) * h);
  photo.resize(static_cast<size_t>(w) * h);
  const Backprojector bp(camera);
  for (int y = 0; y < h; ++y) {
    const bool interior_row = y > 0 && y < h - 1;
    const float* d = depth_m.ptr<float>(y);
    const float* du = interior_row ? depth_m.ptr<float>(y - 1) : nullptr;
    const float* dd = interior_row ? depth_m.ptr<float>(y + 1) : nullptr;
    const float* g = gray.ptr<float>(y);
    const float* gu = interior_row ? gray.ptr<float>(y - 1) : nullptr;
    const float* gd = interior_row ? gray.ptr<float>(y + 1) : nullptr;
    GeoTexel* geo_row = geo.data() + static_cast<size_t>(y) * w;
    PhotoTexel* photo_row = photo.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      GeoTexel& t = geo_row[x];
      PhotoTexel& p = photo_row[x];
      t = GeoTexel{d[x] > 0.0f ? d[x] : 0.0f, 0, 0, 0};
      p = PhotoTexel{g[x], 0, 0, 0};
      if (!(t.z > 0.0f) || !interior_row || x == 0 || x == w - 1) continue;
      Eigen::Vector3f n;
      if (normal_at(du, d, dd, x, y, bp, max_depth_jump_m, n)) {
        t.nx = n.x();
        t.ny = n.y();
        t.nz = n.z();
      }
      if (!(d[x - 1] > 0.0f && d[x + 1] > 0.0f && du[x] > 0.0f && dd[x] > 0.0f)) continue;
      p.gx = 0.5f * (g[x + 1] - g[x - 1]);
      p.gy = 0.5f * (gd[x] - gu[x]);
      p.ok = 1.0f;
    }
  }
  // ok of the 2x2 block from here (in place: the entries read are rewritten later).
  for (int y = 0; y < h; ++y) {
    PhotoTexel* row = photo.data() + static_cast<size_t>(y) * w;
    const PhotoTexel* below = y + 1 < h ? row + w : nullptr;
    for (int x = 0; x < w; ++x) {
      const bool inside = below != nullptr && x + 1 < w;
      row[x].ok = inside ? row[x].ok * row[x + 1].ok * below[x].ok * below[x + 1].ok : 0.0f;
    }
  }
}

}  // namespace splatmap::coarse
