#include "core/map/gaussian_map.hpp"

#include <algorithm>
#include <limits>
#include <string>

namespace splatmap {
namespace {

/// Opacity kept away from 0 and 1 by logit() so the logit stays finite (|logit| <= ~13.8).
constexpr float kLogitEps = 1e-6f;

Error invalid(size_t i, const std::string& what) {
  return Error{ErrorCode::kInvalidArgument, "gaussian " + std::to_string(i) + ": " + what};
}

/// Index of the first non-finite value in `values` [N, stride], as a Gaussian index, or N.
size_t first_non_finite(std::span<const float> values, size_t stride) {
  for (size_t k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k])) return k / stride;
  }
  return values.size() / stride;
}

}  // namespace

float logit(float p) {
  const float q = std::clamp(p, kLogitEps, 1.0f - kLogitEps);
  return std::log(q / (1.0f - q));
}

void GaussianStats::resize(size_t n) {
  times_seen.resize(n, 0);
  optimised_steps.resize(n, 0);
  contribution_sum.resize(n, 0.0f);
  max_radius_px.resize(n, 0.0f);
  created_frame.resize(n, 0);
  depth_guessed.resize(n, 0);
}

GaussianMap::GaussianMap(int sh_degree) : sh_degree_(sh_degree) {
  SPLATMAP_CHECK(sh_degree >= 0 && sh_degree <= kMaxShDegree, "sh_degree must be in 0..3");
}

void GaussianMap::reserve(size_t n) {
  means_.reserve(3 * n);
  log_scales_.reserve(3 * n);
  quats_.reserve(4 * n);
  opacity_logits_.reserve(n);
  sh_dc_.reserve(3 * n);
  sh_rest_.reserve(sh_rest_stride() * n);
  stats_.times_seen.reserve(n);
  stats_.optimised_steps.reserve(n);
  stats_.contribution_sum.reserve(n);
  stats_.max_radius_px.reserve(n);
  stats_.created_frame.reserve(n);
  stats_.depth_guessed.reserve(n);
}

void GaussianMap::clear() { resize(0); }

void GaussianMap::resize(size_t n) {
  SPLATMAP_CHECK(n <= static_cast<size_t>(std::numeric_limits<int32_t>::max()),
                 "GaussianMap: more Gaussians than int32 indices");
  const size_t old_n = size();
  means_.resize(3 * n, 0.0f);
  log_scales_.resize(3 * n, 0.0f);
  quats_.resize(4 * n, 0.0f);
  for (size_t i = old_n; i < n; ++i) quats_[4 * i] = 1.0f;
  opacity_logits_.resize(n, 0.0f);
  sh_dc_.resize(3 * n, 0.0f);
  sh_rest_.resize(sh_rest_stride() * n, 0.0f);
  stats_.resize(n);
}

void GaussianMap::push_back(const GaussianParams& p) {
  SPLATMAP_CHECK(p.sh_rest.size() == sh_rest_stride(), "push_back: sh_rest size != map's");
  const size_t i = size();
  resize(i + 1);
  std::copy_n(p.mean.data(), 3, &means_[3 * i]);
  std::copy_n(p.log_scale.data(), 3, &log_scales_[3 * i]);
  std::copy_n(p.quat.data(), 4, &quats_[4 * i]);
  opacity_logits_[i] = p.opacity_logit;
  std::copy_n(p.sh_dc.data(), 3, &sh_dc_[3 * i]);
  std::copy(p.sh_rest.begin(), p.sh_rest.end(), sh_rest_.begin() + sh_rest_stride() * i);
}

GaussianParams GaussianMap::get(size_t i) const {
  SPLATMAP_CHECK(i < size(), "GaussianMap::get: index out of range");
  GaussianParams p;
  p.mean = Eigen::Map<const Eigen::Vector3f>(&means_[3 * i]);
  p.log_scale = Eigen::Map<const Eigen::Vector3f>(&log_scales_[3 * i]);
  p.quat = Eigen::Map<const Eigen::Vector4f>(&quats_[4 * i]);
  p.opacity_logit = opacity_logits_[i];
  p.sh_dc = Eigen::Map<const Eigen::Vector3f>(&sh_dc_[3 * i]);
  const auto rest = sh_rest_.begin() + static_cast<ptrdiff_t>(sh_rest_stride() * i);
  p.sh_rest.assign(rest, rest + static_cast<ptrdiff_t>(sh_rest_stride()));
  return p;
}

void GaussianMap::append(const GaussianMap& other) {
  SPLATMAP_CHECK(other.sh_degree_ == sh_degree_, "append: SH degree differs");
  const auto cat = [](auto& dst, const auto& src) {
    dst.insert(dst.end(), src.begin(), src.end());
  };
  cat(means_, other.means_);
  cat(log_scales_, other.log_scales_);
  cat(quats_, other.quats_);
  cat(opacity_logits_, other.opacity_logits_);
  cat(sh_dc_, other.sh_dc_);
  cat(sh_rest_, other.sh_rest_);
  cat(stats_.times_seen, other.stats_.times_seen);
  cat(stats_.optimised_steps, other.stats_.optimised_steps);
  cat(stats_.contribution_sum, other.stats_.contribution_sum);
  cat(stats_.max_radius_px, other.stats_.max_radius_px);
  cat(stats_.created_frame, other.stats_.created_frame);
  cat(stats_.depth_guessed, other.stats_.depth_guessed);
}

size_t GaussianMap::bytes_per_gaussian() const {
  return sizeof(float) * (3 + 3 + 4 + 1 + 3 + sh_rest_stride()) + 2 * sizeof(uint32_t) +
         2 * sizeof(float) + sizeof(int64_t) + sizeof(uint8_t);
}

std::vector<int32_t> GaussianMap::compact(const std::vector<uint8_t>& keep) {
  SPLATMAP_CHECK(keep.size() == size(), "compact: keep mask size != map size");
  std::vector<int32_t> remap(keep.size(), -1);
  int32_t next = 0;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (keep[i] != 0) remap[i] = next++;
  }
  apply_remap(remap, 3, means_);
  apply_remap(remap, 3, log_scales_);
  apply_remap(remap, 4, quats_);
  apply_remap(remap, 1, opacity_logits_);
  apply_remap(remap, 3, sh_dc_);
  apply_remap(remap, sh_rest_stride(), sh_rest_);
  apply_remap(remap, 1, stats_.times_seen);
  apply_remap(remap, 1, stats_.optimised_steps);
  apply_remap(remap, 1, stats_.contribution_sum);
  apply_remap(remap, 1, stats_.max_radius_px);
  apply_remap(remap, 1, stats_.created_frame);
  apply_remap(remap, 1, stats_.depth_guessed);
  return remap;
}

Status GaussianMap::validate() const {
  const size_t n = size();
  const bool sizes_ok = means_.size() == 3 * n && log_scales_.size() == 3 * n &&
                        quats_.size() == 4 * n && sh_dc_.size() == 3 * n &&
                        sh_rest_.size() == sh_rest_stride() * n && stats_.times_seen.size() == n &&
                        stats_.optimised_steps.size() == n && stats_.contribution_sum.size() == n &&
                        stats_.max_radius_px.size() == n && stats_.created_frame.size() == n &&
                        stats_.depth_guessed.size() == n;
  if (!sizes_ok) {
    return Error{ErrorCode::kInvalidArgument,
                 "GaussianMap arrays disagree in size (N = " + std::to_string(n) + ")"};
  }
  const struct {
    const char* name;
    std::span<const float> values;
    size_t stride;
  } fields[] = {{"mean", means_, 3},
                {"log_scale", log_scales_, 3},
                {"quat", quats_, 4},
                {"opacity_logit", opacity_logits_, 1},
                {"sh_dc", sh_dc_, 3},
                {"sh_rest", sh_rest_, sh_rest_stride()},
                {"contribution_sum", stats_.contribution_sum, 1},
                {"max_radius_px", stats_.max_radius_px, 1}};
  for (const auto& f : fields) {
    if (f.stride == 0) continue;
    const size_t bad = first_non_finite(f.values, f.stride);
    if (bad < n) return invalid(bad, std::string(f.name) + " is not finite");
  }
  for (size_t i = 0; i < n; ++i) {
    const float* q = &quats_[4 * i];
    if (q[0] == 0.0f && q[1] == 0.0f && q[2] == 0.0f && q[3] == 0.0f) {
      return invalid(i, "quaternion is zero");
    }
  }
  return std::nullopt;
}

}  // namespace splatmap
