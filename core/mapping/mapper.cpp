// Mapper: window bookkeeping, the optimisation loop and its time budget. The operations live in
// gaussian_adam (optimiser), mapping_loss (objective), map_expansion and map_pruning.
#include "core/mapping/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <limits>

#include "core/common/timing.hpp"
#include "core/mapping/gaussian_adam.hpp"
#include "core/mapping/map_expansion.hpp"
#include "core/mapping/map_pruning.hpp"
#include "core/mapping/mapping_loss.hpp"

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

/// Pixel ids of the strided grid with phase k: offsets (k mod s, (k / s) mod s), so s^2
/// consecutive phases cover every pixel once.
void strided_grid(int width, int height, int stride, int phase, std::vector<int32_t>& ids) {
  const int ox = phase % stride;
  const int oy = (phase / stride) % stride;
  ids.clear();
  for (int y = oy; y < height; y += stride) {
    for (int x = ox; x < width; x += stride) ids.push_back(y * width + x);
  }
}

}  // namespace

struct Mapper::Optimizer {
  GaussianAdam adam;
  raster::RenderGradients grads;
  std::vector<float> v_color;   // [H, W, 3] dL/dC
  std::vector<float> v_depth;   // [H, W] dL/dD
  std::vector<float> v_alpha;   // [H, W] dL/dO
  std::vector<int32_t> pixels;  // optimisation pixel subset (pixel_stride > 1)
  std::vector<uint8_t> active;  // [N] Gaussians visible in the last optimisation render
  std::vector<uint8_t> keep;    // [N] pruning scratch
  std::vector<uint32_t> votes;  // [N] pruning scratch
  cv::Mat skip;                 // [H, W] expansion skip mask
  // Backtracking scratch.
  raster::RenderGradients back_grads;
  std::vector<size_t> history_ids;      // K_rand of this keyframe
  size_t history_next = 0;              // the next of history_ids to use
  std::vector<int32_t> history_pixels;  // strided subset of a history view
  int history_phase = 0;
  ProcessedFrame history_frame;
  int pixel_phase = 0;             // phase of the next strided optimisation render
  double mean_iteration_ms = 0.0;  // estimate from earlier calls, 0 = none yet
  double forward_ms = 0.0;         // last full forward render time (expansion)
};

Mapper::Mapper(const MapperConfig& config, const raster::RasterConfig& raster,
               const MapBudgetConfig& budget, const CompactionConfig& compaction,
               const MaskingConfig& masking, double tau_track, Executor& executor)
    : config_(config),
      budget_(budget),
      compaction_(compaction),
      masking_(masking),
      tau_track_(tau_track),
      executor_(&executor),
      raster_(std::make_unique<raster::Rasterizer>(raster, executor)),
      adam_(std::make_unique<Optimizer>()),
      history_(masking.enabled ? masking.history_size : 0, config.seed + 1),
      rng_(config.seed) {
  SPLATMAP_CHECK(!config.validate().has_value(), "MapperConfig does not validate");
  SPLATMAP_CHECK(!budget.validate().has_value(), "MapBudgetConfig does not validate");
  SPLATMAP_CHECK(!compaction.validate().has_value(), "CompactionConfig does not validate");
  SPLATMAP_CHECK(!masking.validate().has_value(), "MaskingConfig does not validate");
}

Mapper::~Mapper() = default;

MappingResult Mapper::add_keyframe(Keyframe keyframe, const std::function<void()>& on_expanded) {
  const Clock::time_point t0 = Clock::now();
  const ProcessedFrame& f = keyframe.frame;
  SPLATMAP_CHECK(f.rgb.type() == CV_32FC3 && f.depth_m.type() == CV_32FC1 &&
                     f.weight.type() == CV_32FC1 && f.depth_m.size() == f.rgb.size() &&
                     f.weight.size() == f.rgb.size() && f.camera.width == f.width() &&
                     f.camera.height == f.height(),
                 "Mapper::add_keyframe: keyframe images or camera inconsistent");
  backtrack_views_ = 0;
  adam_->history_ids.clear();  // a fresh K_rand for this keyframe
  {                            // the masks, against the window before this keyframe joins it
    std::vector<DepthView> refs;
    refs.reserve(window_.size());
    for (const Keyframe& w : window_) refs.push_back({&w.frame, w.T_w_c});
    make_keyframe_masks(keyframe.frame, keyframe.T_w_c, keyframe.visibility, refs, tau_track_,
                        masking_, keyframe.masks);
  }
  MappingResult result;
  result.masked_fraction = keyframe.masks.masked_fraction;
  result.geometric_dynamic_fraction = keyframe.masks.geometric_dynamic_fraction;
  result.breaker_tripped = keyframe.masks.breaker_tripped;
  result.mask_iou = keyframe.frame.reference_mask.empty()
                        ? std::numeric_limits<double>::quiet_NaN()
                        : dynamic_iou(keyframe.expand_mask(), keyframe.frame.reference_mask);
  keyframe.visibility.release();  // used up
  window_.push_back(std::move(keyframe));
  while (static_cast<int>(window_.size()) > config_.window_size) {
    const Keyframe& old = window_.front();
    history_.offer(old.id, old.frame, old.T_w_c, old.back_mask());
    if (refines_poses()) retired_poses_.emplace_back(old.id, old.T_w_c);
    window_.pop_front();
  }
  Keyframe& kf = window_.back();

  result.cap = gaussian_cap();
  const bool compacting = result.cap > 0 && compaction_.method != CompactionMethod::kNone;
  if (compacting && static_cast<double>(map_.size()) >= budget_.high_water * result.cap) {
    result.compactions.push_back(compact_to(low_water(result.cap)));
  }
  const size_t before = map_.size();
  result.added = expand(kf);
  enforce_budget_after_expansion(before, result);
  result.peak_size = static_cast<int64_t>(map_.size());
  if (on_expanded) on_expanded();
  adam_->pixel_phase = 0;  // the first iteration and the final evaluation see the same pixels
  result.iterations = iterate(config_.max_iterations, config_.budget_ms, ms_since(t0),
                              adam_->forward_ms, true, &result.loss_first);
  adam_->pixel_phase = 0;
  result.loss_last = optimise_step(kf, StepMode::kStats);
  result.removed = prune();
  result.map_size = static_cast<int64_t>(map_.size());
  result.memory = memory();
  result.backtrack_views = backtrack_views_;
  if (!map_.empty()) {  // the largest rasterizer bytes per Gaussian seen (gaussian_cap())
    raster_bytes_per_gaussian_ =
        std::max(raster_bytes_per_gaussian_,
                 static_cast<double>(result.memory.rasterizers) / static_cast<double>(map_.size()));
  }
  result.time_ms = ms_since(t0);
  return result;
}

int Mapper::refine(int iterations, double budget_ms) {
  if (window_.empty()) return 0;
  return iterate(iterations, budget_ms, 0.0, 0.0, false, nullptr);
}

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

void Mapper::restore(GaussianMap map) {
  map_ = std::move(map);
  if (refines_poses()) {
    for (const Keyframe& kf : window_) retired_poses_.emplace_back(kf.id, kf.T_w_c);
  }
  window_.clear();
  history_.clear();       // its poses belong to the previous map
  adam_->adam.resize(0);  // compact() and expansion grow it again as Gaussians are optimised
}

int Mapper::iterate(int iterations, double budget_ms, double elapsed_ms, double reserve_ms,
                    bool newest_first, double* first_loss) {
  const Clock::time_point t0 = Clock::now();
  int done = 0;
  double spent_ms = 0.0;  // time of the iterations of this call
  for (; done < iterations; ++done) {
    if (interrupt_ != nullptr && interrupt_->load(std::memory_order_relaxed)) break;
    if (budget_ms > 0.0) {
      const double now_ms = elapsed_ms + ms_since(t0);
      const double estimate_ms = done > 0 ? spent_ms / done : adam_->mean_iteration_ms;
      if (now_ms + estimate_ms + reserve_ms > budget_ms) break;
    }
    const Clock::time_point ti = Clock::now();
    const double loss = optimise_step(pick_keyframe(done, newest_first), StepMode::kApply);
    spent_ms += ms_since(ti);
    if (done == 0 && first_loss != nullptr) *first_loss = loss;
  }
  if (done > 0) adam_->mean_iteration_ms = spent_ms / done;
  return done;
}

std::optional<SE3> Mapper::keyframe_pose(int64_t id) const {
  for (const Keyframe& kf : window_) {
    if (kf.id == id) return kf.T_w_c;
  }
  for (auto it = retired_poses_.rbegin(); it != retired_poses_.rend(); ++it) {
    if (it->first == id) return it->second;
  }
  return std::nullopt;
}

Keyframe& Mapper::pick_keyframe(int iteration, bool newest_first) {
  SPLATMAP_CHECK(!window_.empty(), "Mapper: empty window");
  if (newest_first) {
    if (iteration % 2 == 0 || window_.size() == 1) return window_.back();
    std::uniform_int_distribution<size_t> earlier(0, window_.size() - 2);
    return window_[earlier(rng_)];
  }
  std::uniform_int_distribution<size_t> any(0, window_.size() - 1);
  return window_[any(rng_)];
}

double Mapper::optimise_step(Keyframe& kf, StepMode mode) {
  Optimizer& opt = *adam_;
  const int w = kf.frame.width();
  const int h = kf.frame.height();
  raster::RenderSubset subset;
  if (config_.pixel_stride > 1) {
    strided_grid(w, h, config_.pixel_stride, opt.pixel_phase++, opt.pixels);
    subset.pixel_ids = opt.pixels;
  }
  const raster::RenderView view{kf.frame.camera, kf.T_w_c.inverse(), Eigen::Vector3f::Zero()};
  const raster::RenderOutput& render = raster_->forward(map_, view, subset);
  const size_t num_pixels = static_cast<size_t>(w) * h;
  opt.v_color.assign(3 * num_pixels, 0.0f);
  opt.v_depth.assign(num_pixels, 0.0f);
  opt.v_alpha.assign(num_pixels, 0.0f);
  const ImageLossWeights weights{static_cast<float>(config_.color_weight),
                                 static_cast<float>(config_.depth_weight)};
  const double image = image_loss(render, kf.frame, kf.map_mask(), subset.pixel_ids, weights,
                                  opt.v_color.data(), opt.v_depth.data(), opt.v_alpha.data());
  if (mode != StepMode::kApply) {
    if (mode == StepMode::kStats) update_stats(render);
    return image + isotropy_loss(map_, render.visible, config_.isotropy_weight, nullptr);
  }
  opt.active.assign(render.visible.begin(), render.visible.end());
  const bool refine_pose = !kf.starts_segment && refines_poses();
  raster_->backward({opt.v_color.data(), opt.v_depth.data(), opt.v_alpha.data()}, opt.grads, true,
                    refine_pose);
  if (refine_pose) {  // the rasterizer's pose is T_c_w(xi) = exp(xi) T_c_w
    Vector6d lr;
    lr << Eigen::Vector3d::Constant(config_.lr_pose_m),
        Eigen::Vector3d::Constant(config_.lr_pose_rad);
    const SE3 T_c_w = SE3::exp(-kf.pose_adam.step(opt.grads.v_pose, lr)) * kf.T_w_c.inverse();
    kf.T_w_c = T_c_w.inverse();
  }
  backtrack();
  const double iso =
      isotropy_loss(map_, opt.active, config_.isotropy_weight, &opt.grads.v_log_scales);
  const AdamRates rates{
      static_cast<float>(config_.lr_means_m), static_cast<float>(config_.lr_log_scales),
      static_cast<float>(config_.lr_quats), static_cast<float>(config_.lr_opacity_logits),
      static_cast<float>(config_.lr_sh_dc)};
  opt.adam.resize(map_.size());
  opt.adam.step(opt.grads, opt.active, rates, *executor_, map_);
  return image + iso;
}

void Mapper::backtrack() {
  Optimizer& opt = *adam_;
  if (masking_.backtrack_keyframes == 0 || masking_.backtrack_weight == 0.0 ||
      history_.size() == 0) {
    return;
  }
  // One history view per step, from the K_rand drawn for this keyframe in turn (header).
  const float s = static_cast<float>(masking_.backtrack_weight * masking_.backtrack_keyframes /
                                     config_.window_size);
  const ImageLossWeights weights{static_cast<float>(config_.color_weight) * s,
                                 static_cast<float>(config_.depth_weight) * s};
  if (opt.history_ids.empty() || opt.history_next >= opt.history_ids.size()) {
    history_.sample(masking_.backtrack_keyframes, opt.history_ids);
    opt.history_next = 0;
  }
  raster::RenderGradients& g = opt.grads;
  const raster::RenderGradients& b = opt.back_grads;
  {
    const size_t i = opt.history_ids[opt.history_next++];
    SE3 T_w_c;
    history_.load(i, opt.history_frame, &T_w_c);
    const raster::RenderView view{opt.history_frame.camera, T_w_c.inverse(),
                                  Eigen::Vector3f::Zero()};
    raster::RenderSubset subset;
    if (masking_.backtrack_pixel_stride > 1) {
      strided_grid(opt.history_frame.width(), opt.history_frame.height(),
                   masking_.backtrack_pixel_stride, opt.history_phase++, opt.history_pixels);
      subset.pixel_ids = opt.history_pixels;
    }
    const raster::RenderOutput& render = raster_->forward(map_, view, subset);
    const size_t n = static_cast<size_t>(render.width) * render.height;
    opt.v_color.assign(3 * n, 0.0f);
    opt.v_depth.assign(n, 0.0f);
    opt.v_alpha.assign(n, 0.0f);
    image_loss(render, opt.history_frame, opt.history_frame.weight, subset.pixel_ids, weights,
               opt.v_color.data(), opt.v_depth.data(), opt.v_alpha.data());
    raster_->backward({opt.v_color.data(), opt.v_depth.data(), opt.v_alpha.data()}, opt.back_grads,
                      true, false);
    // Accumulate: the rasterizer's backward overwrites its output.
    for (size_t k = 0; k < g.v_means.size(); ++k) g.v_means[k] += b.v_means[k];
    for (size_t k = 0; k < g.v_log_scales.size(); ++k) g.v_log_scales[k] += b.v_log_scales[k];
    for (size_t k = 0; k < g.v_quats.size(); ++k) g.v_quats[k] += b.v_quats[k];
    for (size_t k = 0; k < g.v_opacity_logits.size(); ++k) {
      g.v_opacity_logits[k] += b.v_opacity_logits[k];
    }
    for (size_t k = 0; k < g.v_sh_dc.size(); ++k) g.v_sh_dc[k] += b.v_sh_dc[k];
    for (size_t k = 0; k < opt.active.size(); ++k) opt.active[k] |= render.visible[k];
    ++backtrack_views_;
  }
}

void Mapper::update_stats(const raster::RenderOutput& render) {
  GaussianStats& stats = map_.stats();
  SPLATMAP_CHECK(render.visible.size() == map_.size(), "Mapper: render stats not sized to map");
  for (size_t i = 0; i < map_.size(); ++i) {
    stats.times_seen[i] += render.visible[i];
    stats.contribution_sum[i] += render.contribution[i];
    stats.max_radius_px[i] = std::max(stats.max_radius_px[i], render.radius_px[i]);
  }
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
