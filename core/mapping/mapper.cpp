// Mapper: window bookkeeping, the optimisation loop and its time budget (the map's growth and its
// limits are in mapper_edits.cpp). The operations live in gaussian_adam (optimiser), mapping_loss
// (objective), map_expansion and map_pruning.
#include "core/mapping/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <limits>

#include "core/common/timing.hpp"
#include "core/mapping/mapper_optimizer.hpp"
#include "core/mapping/mapping_loss.hpp"

namespace splatmap {
namespace {

using Clock = SteadyClock;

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
                              adam_->forward_ms, Pick::kNewestFirst, &result.loss_first);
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
  return iterate(iterations, budget_ms, 0.0, 0.0, Pick::kWindow, nullptr);
}

int Mapper::refine_kept(int iterations, double budget_ms) {
  if (window_.empty()) return 0;
  return iterate(iterations, budget_ms, 0.0, 0.0, Pick::kKept, nullptr);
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
                    Pick pick, double* first_loss) {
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
    const double loss =
        optimise_step(pick_keyframe(done, pick), StepMode::kApply, pick != Pick::kKept);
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

Keyframe& Mapper::pick_keyframe(int iteration, Pick pick) {
  SPLATMAP_CHECK(!window_.empty(), "Mapper: empty window");
  if (pick == Pick::kKept) {
    std::uniform_int_distribution<size_t> any(0, kept_keyframes() - 1);
    const size_t i = any(rng_);
    if (i < window_.size()) return window_[i];
    history_view_.masks = {};  // map_mask() is then the entry's M_back (load() sets weight)
    history_.load(i - window_.size(), history_view_.frame, &history_view_.T_w_c);
    return history_view_;
  }
  if (pick == Pick::kNewestFirst) {
    if (iteration % 2 == 0 || window_.size() == 1) return window_.back();
    std::uniform_int_distribution<size_t> earlier(0, window_.size() - 2);
    return window_[earlier(rng_)];
  }
  std::uniform_int_distribution<size_t> any(0, window_.size() - 1);
  return window_[any(rng_)];
}

double Mapper::optimise_step(Keyframe& kf, StepMode mode, bool backtrack_view) {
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
  // A history entry's pose is no longer refined (its keyframe left the window).
  const bool refine_pose = !kf.starts_segment && refines_poses() && &kf != &history_view_;
  raster_->backward({opt.v_color.data(), opt.v_depth.data(), opt.v_alpha.data()}, opt.grads, true,
                    refine_pose);
  if (refine_pose) {  // the rasterizer's pose is T_c_w(xi) = exp(xi) T_c_w
    Vector6d lr;
    lr << Eigen::Vector3d::Constant(config_.lr_pose_m),
        Eigen::Vector3d::Constant(config_.lr_pose_rad);
    const SE3 T_c_w = SE3::exp(-kf.pose_adam.step(opt.grads.v_pose, lr)) * kf.T_w_c.inverse();
    kf.T_w_c = T_c_w.inverse();
  }
  if (backtrack_view) backtrack();
  const double iso =
      isotropy_loss(map_, opt.active, config_.isotropy_weight, &opt.grads.v_log_scales);
  const AdamRates rates{
      static_cast<float>(config_.lr_means_m), static_cast<float>(config_.lr_log_scales),
      static_cast<float>(config_.lr_quats),   static_cast<float>(config_.lr_opacity_logits),
      static_cast<float>(config_.lr_sh_dc),   static_cast<uint32_t>(config_.lr_warmup_steps)};
  opt.adam.resize(map_.size());
  opt.adam.step(opt.grads, opt.active, rates, *executor_, map_);
  std::vector<uint32_t>& steps = map_.stats().optimised_steps;
  for (size_t i = 0; i < map_.size(); ++i) steps[i] += opt.active[i] != 0 ? 1 : 0;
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

}  // namespace splatmap
