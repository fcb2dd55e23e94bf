#include "core/masking/dynamic_masks.hpp"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/common/check.hpp"

namespace splatmap {
namespace {

constexpr float kMinReferenceZ = 0.05f;  // reference points nearer than this are not checked

bool is_mask(const cv::Mat& m, const cv::Size& size) {
  return m.type() == CV_32FC1 && m.size() == size;
}

/// A reference view reduced to what the per-pixel test needs.
struct Reference {
  Eigen::Matrix3f R_j_k;
  Eigen::Vector3f t_j_k;
  float fx, fy, cx, cy;
  int width, height;
  const cv::Mat* depth_m;
};

}  // namespace

void dilate_dynamic(const cv::Mat& static_mask, int radius_px, cv::Mat& out) {
  SPLATMAP_CHECK(static_mask.type() == CV_32FC1 && radius_px >= 0,
                 "dilate_dynamic: mask must be CV_32FC1 and the radius >= 0");
  double lowest = 1.0;
  if (radius_px > 0) cv::minMaxLoc(static_mask, &lowest);
  if (radius_px == 0 || lowest >= 1.0) {  // nothing to dilate
    if (&out != &static_mask) static_mask.copyTo(out);
    return;
  }
  // 1 - dilate(1 - M) = erode(M) for a 0/1 mask (erosion of the static set by the same kernel).
  const cv::Mat kernel =
      cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius_px + 1, 2 * radius_px + 1));
  cv::erode(static_mask, out, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
}

void visibility_mask(const cv::Mat& alpha, double tau, cv::Mat& out) {
  SPLATMAP_CHECK(alpha.type() == CV_32FC1, "visibility_mask: alpha must be CV_32FC1");
  cv::Mat above;
  cv::compare(alpha, tau, above, cv::CMP_GT);  // 255 / 0
  above.convertTo(out, CV_32FC1, 1.0 / 255.0);
}

int64_t geometric_mask(const ProcessedFrame& frame, const SE3& T_w_c,
                       std::span<const DepthView> references, double tau_geo_m, cv::Mat& out) {
  const int w = frame.width();
  const int h = frame.height();
  out.create(h, w, CV_32FC1);
  out.setTo(1.0f);
  std::vector<Reference> refs;
  refs.reserve(references.size());
  for (const DepthView& r : references) {
    SPLATMAP_CHECK(r.frame != nullptr && r.frame->depth_m.type() == CV_32FC1,
                   "geometric_mask: reference without depth");
    const SE3 T_j_k = r.T_w_c.inverse() * T_w_c;
    const PinholeCamera& c = r.frame->camera;
    refs.push_back({T_j_k.rotation_matrix().cast<float>(), T_j_k.translation().cast<float>(),
                    static_cast<float>(c.fx), static_cast<float>(c.fy), static_cast<float>(c.cx),
                    static_cast<float>(c.cy), r.frame->width(), r.frame->height(),
                    &r.frame->depth_m});
  }
  if (refs.empty()) return 0;
  const PinholeCamera& cam = frame.camera;
  const float tau = static_cast<float>(tau_geo_m);
  int64_t dynamic = 0;
  for (int y = 0; y < h; ++y) {
    const float* depth = frame.depth_m.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const float d = depth[x];
      if (!(d > 0.0f)) continue;
      const Eigen::Vector3f p_k(static_cast<float>((x - cam.cx) / cam.fx) * d,
                                static_cast<float>((y - cam.cy) / cam.fy) * d, d);
      bool static_vote = false;
      bool dynamic_vote = false;
      for (const Reference& r : refs) {
        const Eigen::Vector3f p = r.R_j_k * p_k + r.t_j_k;
        if (!(p.z() > kMinReferenceZ)) continue;
        const int u = static_cast<int>(std::lround(r.fx * p.x() / p.z() + r.cx));
        const int v = static_cast<int>(std::lround(r.fy * p.y() / p.z() + r.cy));
        if (u < 0 || v < 0 || u >= r.width || v >= r.height) continue;
        const float d_j = r.depth_m->ptr<float>(v)[u];
        if (!(d_j > 0.0f)) continue;  // no observation: abstain
        if (std::abs(p.z() - d_j) < tau) {
          static_vote = true;
          break;
        }
        dynamic_vote = dynamic_vote || d_j > p.z() + tau;  // sees through the point
      }
      if (dynamic_vote && !static_vote) {
        o[x] = 0.0f;
        ++dynamic;
      }
    }
  }
  return dynamic;
}

void make_keyframe_masks(const ProcessedFrame& frame, const SE3& T_w_c, const cv::Mat& alpha,
                         std::span<const DepthView> references, double tau_track,
                         const MaskingConfig& config, KeyframeMasks& out) {
  const cv::Size size(frame.width(), frame.height());
  SPLATMAP_CHECK(is_mask(frame.weight, size), "make_keyframe_masks: frame weight not a mask");
  SPLATMAP_CHECK(alpha.empty() || is_mask(alpha, size),
                 "make_keyframe_masks: opacity image differs from the frame");
  out.geometric_dynamic_fraction = 0.0;
  out.breaker_tripped = false;
  if (!config.enabled) {  // nothing masked but where the sensor saw nothing (frame.no_data)
    for (cv::Mat* m : {&out.expand, &out.map, &out.back}) {
      m->create(size, CV_32FC1);
      m->setTo(1.0f);
      if (!frame.no_data.empty()) m->setTo(0.0f, frame.no_data);
    }
    out.masked_fraction = 0.0;
    return;
  }
  const cv::Mat& sem = frame.weight;  // M'_sem (dilated on the tracking side)
  cv::Mat vis_map, vis_track;
  if (alpha.empty()) {
    vis_map = cv::Mat::ones(size, CV_32FC1);
    vis_track = vis_map;
  } else {
    visibility_mask(alpha, config.visibility ? config.tau_map : -1.0, vis_map);
    visibility_mask(alpha, config.visibility ? tau_track : -1.0, vis_track);
    // Pixels without observed depth keep M_vis = 1: the tracker's render leaves out the
    // Gaussians of guessed depth (tracker.cpp) that hold those pixels' colour.
    const cv::Mat no_depth = frame.depth_m <= 0.0f;
    vis_map.setTo(1.0f, no_depth);
    vis_track.setTo(1.0f, no_depth);
  }
  if (!config.decoupled) {  // ablation: every stage takes M_track
    cv::multiply(sem, vis_track, out.map);
    out.map.copyTo(out.expand);
    out.map.copyTo(out.back);
  } else {
    cv::Mat geo;
    if (config.geometric) {
      const int64_t dynamic = geometric_mask(frame, T_w_c, references, config.tau_geo_m, geo);
      out.geometric_dynamic_fraction =
          static_cast<double>(dynamic) / static_cast<double>(size.area());
      out.breaker_tripped = out.geometric_dynamic_fraction > config.tau_break;
    }
    if (!config.geometric || out.breaker_tripped) geo = cv::Mat::ones(size, CV_32FC1);
    cv::multiply(sem, geo, out.expand);
    cv::multiply(sem, vis_map, out.back);
    cv::multiply(out.expand, vis_map, out.map);
  }
  int64_t valid = 0, masked = 0;
  for (int y = 0; y < size.height; ++y) {
    const float* d = frame.depth_m.ptr<float>(y);
    const float* m = out.map.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      if (!(d[x] > 0.0f)) continue;
      ++valid;
      masked += m[x] < 0.5f;
    }
  }
  out.masked_fraction = valid > 0 ? static_cast<double>(masked) / static_cast<double>(valid) : 0.0;
}

double dynamic_iou(const cv::Mat& a, const cv::Mat& b) {
  SPLATMAP_CHECK(a.size() == b.size() && a.type() == CV_32FC1 && b.type() == CV_32FC1,
                 "dynamic_iou: masks differ in size or type");
  int64_t inter = 0, uni = 0;
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* pb = b.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) {
      const bool da = pa[x] < 0.5f;
      const bool db = pb[x] < 0.5f;
      inter += da && db;
      uni += da || db;
    }
  }
  return uni > 0 ? static_cast<double>(inter) / static_cast<double>(uni)
                 : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace splatmap
