// Mapper: the map's growth and its limits, per keyframe: expansion (seeding where the map does
// not explain the keyframe), pruning, the Gaussian cap from the memory budget, and compaction or
// throttling when expansion passes it.
#include <algorithm>
#include <chrono>

#include "core/common/timing.hpp"
#include "core/mapping/map_expansion.hpp"
#include "core/mapping/map_pruning.hpp"
#include "core/mapping/mapper.hpp"
#include "core/mapping/mapper_optimizer.hpp"

namespace splatmap {
namespace {

using Clock = SteadyClock;

// Processed depth is already range-checked (0 = invalid), so seeding accepts any positive depth.
constexpr double kSeedMinDepthM = 1e-3;
constexpr double kSeedMaxDepthM = 1e3;
// The rasterizers' bytes per Gaussian vary with the view (tile entries per Gaussian) and their
// buffers keep their capacity, so a byte cap counts them with this margin over the most measured
// (a 12 % overshoot was measured without it, 160 px, 8 MiB cap).
constexpr double kRasterBytesMargin = 1.5;

}  // namespace

void Mapper::compact(const std::vector<uint8_t>& keep) {
  SPLATMAP_CHECK(keep.size() == map_.size(), "Mapper::compact: keep mask size != map size");
  SPLATMAP_CHECK(adam_->adam.size() <= map_.size(), "Mapper::compact: optimiser ahead of map");
  adam_->adam.resize(map_.size());  // Gaussians not optimised yet get fresh state
  const std::vector<int32_t> remap = map_.compact(keep);
  adam_->adam.apply_remap(remap);
}

void Mapper::apply_edit(const MapEdit& edit) {
  SPLATMAP_CHECK(adam_->adam.size() <= map_.size(), "Mapper::apply_edit: optimiser ahead of map");
  adam_->adam.resize(map_.size());
  apply_map_edit(edit, map_);
  adam_->adam.apply_edit(edit);
}

CompactionRun Mapper::compact_to(size_t target) {
  CompactionRun run;
  Keyframe* probe = window_.size() >= 2 ? &window_[window_.size() - 2]
                    : !window_.empty()  ? &window_.back()
                                        : nullptr;
  if (probe != nullptr) run.loss_before = optimise_step(*probe, StepMode::kEvaluate);
  const Clock::time_point t0 = Clock::now();
  const MapEdit edit = plan_compaction(map_, target, compaction_, *executor_, &run.report);
  apply_edit(edit);
  run.time_ms = ms_since(t0);
  if (probe != nullptr) run.loss_after = optimise_step(*probe, StepMode::kEvaluate);
  return run;
}

size_t Mapper::low_water(int64_t cap) const {
  return static_cast<size_t>(std::max(1.0, budget_.low_water * static_cast<double>(cap)));
}

void Mapper::enforce_budget_after_expansion(size_t before, MappingResult& result) {
  const int64_t cap = result.cap;
  if (cap <= 0 || static_cast<int64_t>(map_.size()) <= cap) return;
  if (compaction_.method != CompactionMethod::kNone) {
    result.compactions.push_back(compact_to(low_water(cap)));
  }
  const int64_t n = static_cast<int64_t>(map_.size());
  if (n <= cap) return;
  // Throttle (reached without compaction: the new Gaussians are the last ones): keep an evenly
  // spread subset of what this expansion added, dropping what exceeds the cap.
  const int64_t first_new = std::min<int64_t>(static_cast<int64_t>(before), n);
  const int64_t added = n - first_new;
  const int64_t keep_new = std::max<int64_t>(0, cap - first_new);
  std::vector<uint8_t>& keep = adam_->keep;
  keep.assign(map_.size(), 1);
  for (int64_t j = 0; j < added; ++j) {  // Bresenham: keep_new of `added`, evenly spaced
    keep[first_new + j] = (j + 1) * keep_new / added > j * keep_new / added;
  }
  int64_t kept = first_new;
  for (int64_t j = 0; j < added; ++j) kept += keep[first_new + j];
  if (kept > cap) std::fill(keep.begin() + cap, keep.end(), 0);  // old ones alone exceed it
  result.throttled = n - std::min(kept, cap);
  result.added -= std::min(result.added, result.throttled);
  compact(keep);
}

int64_t Mapper::gaussian_cap() const {
  int64_t cap = budget_.max_gaussians;
  if (budget_.max_bytes > 0) {
    const MapMemory m = memory();
    const size_t n = std::max<size_t>(map_.size(), 1);
    // Per Gaussian: the map copies and the optimiser exactly, the rasterizers at the most
    // measured so far (workspaces keep their capacity, and views differ in tile entries).
    const double raster = std::max(raster_bytes_per_gaussian_,
                                   static_cast<double>(m.rasterizers) / static_cast<double>(n));
    const double per_gaussian = static_cast<double>(kMapCopies * map_.bytes_per_gaussian() +
                                                    GaussianAdam::kBytesPerGaussian) +
                                kRasterBytesMargin * raster;
    // The window gains the new keyframe's images before the next expansion.
    const int64_t keyframes =
        m.keyframes + (window_.empty() ? 0 : m.keyframes / static_cast<int64_t>(window_.size()));
    const int64_t by_bytes =
        static_cast<int64_t>(static_cast<double>(budget_.max_bytes - keyframes) / per_gaussian);
    cap = cap > 0 ? std::min(cap, by_bytes) : by_bytes;
    cap = std::max<int64_t>(cap, 1);
  }
  return cap;
}

MapMemory Mapper::memory() const {
  MapMemory m;
  m.map_copies = static_cast<int64_t>(kMapCopies * map_.size() * map_.bytes_per_gaussian());
  m.optimizer = static_cast<int64_t>(adam_->adam.size() * GaussianAdam::kBytesPerGaussian);
  m.rasterizers = static_cast<int64_t>(2 * raster_->workspace_bytes());
  for (const Keyframe& kf : window_) {
    for (const cv::Mat* mat : {&kf.frame.rgb, &kf.frame.gray, &kf.frame.depth_m, &kf.frame.weight,
                               &kf.frame.reference_mask, &kf.frame.no_data, &kf.masks.expand,
                               &kf.masks.map, &kf.masks.back}) {
      m.keyframes += static_cast<int64_t>(mat->total() * mat->elemSize());
    }
  }
  m.keyframes += history_.bytes();
  return m;
}

int64_t Mapper::expand(const Keyframe& kf) {
  DepthSeedingConfig seeding;
  seeding.pixel_stride = config_.seed_pixel_stride;
  seeding.scale_factor = config_.seed_scale_factor;
  seeding.surfels = config_.seed_surfels;
  seeding.thickness_ratio = config_.seed_thickness_ratio;
  seeding.initial_opacity = config_.seed_opacity;
  seeding.min_depth_m = kSeedMinDepthM;
  seeding.max_depth_m = kSeedMaxDepthM;
  const float min_alpha = static_cast<float>(config_.expand_min_alpha);
  if (map_.empty()) {
    adam_->skip.release();  // first keyframe: seed every valid pixel
    const int64_t added =
        seed_keyframe(kf, seeding, adam_->skip, map_, config_.seed_smoothing_inv_m);
    return added + (config_.seed_missing_depth
                        ? seed_missing_depth(kf, seeding, nullptr, min_alpha, map_)
                        : 0);
  }
  {
    const Clock::time_point t0 = Clock::now();
    const raster::RenderView view{kf.frame.camera, kf.T_w_c.inverse(), Eigen::Vector3f::Zero()};
    const raster::RenderOutput& render = raster_->forward(map_, view);
    adam_->forward_ms = ms_since(t0);
    const ExpansionThresholds thresholds{static_cast<float>(config_.expand_min_alpha),
                                         static_cast<float>(config_.expand_depth_error_m),
                                         static_cast<float>(config_.expand_color_error)};
    // Missing-depth holes first: seeding appends to the map, the render stays valid.
    const int64_t filled =
        config_.seed_missing_depth ? seed_missing_depth(kf, seeding, &render, min_alpha, map_) : 0;
    if (expansion_skip_mask(render, kf.frame, kf.expand_mask(), thresholds, adam_->skip) == 0) {
      return filled;
    }
    return filled + seed_keyframe(kf, seeding, adam_->skip, map_, config_.seed_smoothing_inv_m);
  }
}

int64_t Mapper::prune() {
  const PruneThresholds thresholds{
      static_cast<float>(config_.prune_min_opacity), static_cast<float>(config_.prune_max_scale_m),
      static_cast<float>(config_.prune_free_space_m), config_.prune_free_space_votes};
  const PruneCounts counts =
      mark_prunable(map_, window_, thresholds, *executor_, adam_->keep, adam_->votes);
  if (counts.total() == 0) return 0;
  compact(adam_->keep);
  return counts.total();
}

}  // namespace splatmap
