#pragma once
// Mapping stage (GS-SLAM style), run on keyframes:
//   1. add the keyframe to a sliding window (oldest dropped beyond window_size);
//   2. expand the map from the keyframe's back-projected depth where the current map renders a
//      hole (opacity below expand_min_alpha) or disagrees with the observed depth or colour
//      ("adaptive 3D Gaussian expansion"), scale from local depth and pixel spacing;
//   3. jointly optimise the Gaussians with Adam (per-parameter learning rates) on
//      color_weight * L1(colour) + depth_weight * L1(depth) + isotropy_weight * L_iso over the
//      window's keyframes (even iterations the new keyframe, odd ones a random earlier one), for
//      max_iterations or until budget_ms would be exceeded (stop when elapsed + mean iteration
//      time + one forward render for the final loss would exceed it); loss terms in
//      mapping_loss.hpp, optimiser in gaussian_adam.hpp (sparse, per-Gaussian bias correction);
//   4. delete transparent, oversized and floating Gaussians (floaters: in front of the observed
//      surface in a window keyframe, i.e. in observed free space).
// The first keyframe initialises the map. Dynamic masking (dynamic_masks.hpp): each new keyframe
// gets M_expand, M_map and M_back from its prior, tracking's opacity and the window; M_expand
// limits seeding, M_map weights its mapping loss and its free-space votes. Stochastic
// backtracking (keyframe_history.hpp): keyframes leaving the window join a small history; each
// keyframe draws K_rand (masking.backtrack_keyframes) of them. Eq. 15 sums, every iteration,
// the |W| window views and the |K_rand| history views weighted lambda_back. On a CPU one view
// costs about the whole per-keyframe budget, so each step here takes one window view (as
// before) and one history view, the next of K_rand in turn, weighted
// lambda_back |K_rand| / |W| by its M_back: the same window : history weight as the paper's
// iteration, in expectation. Rendering all of K_rand in every step left 0 iterations on most
// keyframes here (median; the budget is 250 ms). The history view renders every
// backtrack_pixel_stride-th pixel; gradients of both views are summed before one Adam step. Map
// statistics (times_seen, contribution_sum, max_radius_px) are updated once per keyframe, from the
// render that measures loss_last (the optimisation pixel subset when pixel_stride > 1). Memory cap
// (map_budget.hpp): before expansion, when the map is at map_budget.high_water of its cap,
// compaction (compaction.hpp, default MASC) brings it to low_water; if expansion then takes it past
// the cap, compaction runs again before the grown map is published (so only the mapper's own copy
// ever exceeds the cap, by at most one keyframe's seeds); what compaction cannot remove (method
// none) is throttled: evenly spread new Gaussians are dropped (counted). The edit reaches tracking
// with the next publication. The loss of the previous keyframe is measured right before and after
// each compaction.

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "core/common/status.hpp"
#include "core/compaction/compaction.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/mapping/keyframe.hpp"
#include "core/mapping/map_budget.hpp"
#include "core/masking/keyframe_history.hpp"
#include "core/masking/masking_config.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

struct MapperConfig {
  int window_size = 8;       ///< keyframes in the sliding window (>= 1)
  int max_iterations = 30;   ///< optimisation iterations per keyframe (>= 0)
  double budget_ms = 250.0;  ///< time budget per keyframe, ms; <= 0 = no limit
  bool idle_refine = false;  ///< mapping on its own thread: while no keyframe waits, keep
                             ///< optimising the window (random keyframes, one iteration at
                             ///< a time, each published)
  double final_refine_per_keyframe = 20.0;  ///< when a finite source ends: refinement iterations
                                            ///< (one view each, drawn from every keyframe the
                                            ///< mapper holds: window + history) per such
                                            ///< keyframe; 0 = off
  double final_refine_budget_ms = 10000.0;  ///< time limit of that refinement; <= 0 = no limit
  int pixel_stride = 1;                     ///< optimise on every n-th pixel in x and y (>= 1)
  double color_weight = 0.8;                ///< L1 colour loss weight (GS-SLAM 0.8)
  double depth_weight = 0.3;                ///< L1 depth loss weight (GS-SLAM 0.3), per metre
  double isotropy_weight = 1.0;  ///< weight of L_iso (mapping_loss.hpp: mean over visible
                                 ///< Gaussians of 1/2 |s_a - s_b| of the two largest std-devs,
                                 ///< metres)
  // Adam learning rates, per parameter group (units of the stored parameter per iteration).
  // Tuned for convergence in ~10-40 iterations per keyframe (GS-SLAM's rates are for 100+).
  double lr_means_m = 5e-4;         ///< means, metres
  double lr_log_scales = 3e-2;      ///< log-scales
  double lr_quats = 1e-3;           ///< quaternion components
  double lr_opacity_logits = 5e-2;  ///< opacity logits
  double lr_sh_dc = 3e-2;           ///< SH DC coefficients
  // Warm-up of the means and colours of each Gaussian: its t-th step uses lr x min(1, t / this)
  // (0 = off). Adam's first steps move every coordinate by about lr whatever its gradient's size
  // (sign-like); at the few iterations a keyframe gets on a busy CPU, full-size first steps
  // displaced the seeded surface the tracker aligns to (synthetic scene mapped at the true poses,
  // --oracle-poses: mean tracking error along camera y 1.04 mm, 0.02 mm unoptimised). 100:
  // synthetic ATE at the shipped defaults 0.52-0.55 -> 0.28-0.31 cm (10: 0.47, 30: 0.36).
  int lr_warmup_steps = 100;  ///< means, colours: t-th step lr x min(1, t / this); 0 = off
  // Keyframe pose refinement (MonoGS-style joint optimisation): each step also moves the
  // keyframe's pose along the rasterizer's pose gradient, by Adam on the left increment xi, so
  // the map is fitted to poses that agree with each other. The first keyframe of a map segment
  // stays fixed (it fixes the map's frame). 0 turns a part off.
  double lr_pose_m = 0.0;    ///< keyframe pose refinement, translation, m per iteration (0 = off)
  double lr_pose_rad = 0.0;  ///< keyframe pose refinement, rotation, rad per iteration (0 = off)
  // Expansion.
  int seed_pixel_stride = 2;       ///< expansion samples every n-th pixel (>= 1)
  double seed_scale_factor = 0.5;  ///< new Gaussian in-plane std-dev on the image as a
                                   ///< fraction of the seeding grid spacing
                                   ///< (seed_pixel_stride px)
  bool seed_surfels = true;  ///< seeds are flat discs on the local depth surface (false: spheres)
  double seed_thickness_ratio = 0.1;    ///< surfel std-dev along its normal / in-plane, (0, 1]
  double seed_opacity = 0.95;           ///< opacity of new Gaussians, (0, 1)
  double seed_smoothing_inv_m = 0.005;  ///< seed depth bilateral range sigma, 1/m (0 = off)
  bool seed_missing_depth = true;  ///< also seed holes without observed depth (row-nearest depth)
  double expand_min_alpha = 0.5;   ///< render opacity below this = hole
  double expand_depth_error_m = 0.05;  ///< observed surface in front of the render by more = new
  double expand_color_error = 0.3;     ///< mean |colour error| above this (with depth agreeing
                                       ///< within expand_depth_error_m) also seeds
  // Deletion.
  double prune_min_opacity = 0.05;   ///< Gaussians more transparent than this are removed
  double prune_max_scale_m = 0.15;   ///< Gaussians with a std-dev larger than this are removed
  double prune_free_space_m = 0.05;  ///< floater: centre this far in front of observed depth
  int prune_free_space_votes = 2;    ///< ... in at least this many window keyframes (>= 1)
  uint32_t seed = 7;                 ///< random keyframe choice (deterministic)

  /// Checks the fields; the error names the field (prefix "mapping.") and its bound.
  Status validate() const;
};

/// One compaction run.
struct CompactionRun {
  CompactionReport report;
  double time_ms = 0.0;      ///< planning and applying the edit
  double loss_before = 0.0;  ///< mapping loss of the previous keyframe right before
  double loss_after = 0.0;   ///< ... and right after
};

struct MappingResult {
  int iterations = 0;
  double loss_first = 0.0;                 ///< loss of the first iteration (on the new keyframe)
  double loss_last = 0.0;                  ///< loss of the new keyframe after the last iteration
  int64_t added = 0;                       ///< Gaussians added by expansion
  int64_t removed = 0;                     ///< Gaussians deleted
  int64_t map_size = 0;                    ///< Gaussians after this keyframe
  int64_t peak_size = 0;                   ///< most Gaussians the map held during this keyframe
  int64_t cap = 0;                         ///< the cap in Gaussians in force (0 = none)
  int64_t throttled = 0;                   ///< Gaussians expansion did not add because of the cap
  std::vector<CompactionRun> compactions;  ///< the compaction runs of this keyframe
  MapMemory memory;                        ///< bytes that grow with the map, after this keyframe
  // Masking of this keyframe (dynamic_masks.hpp).
  double masked_fraction = 0.0;             ///< valid-depth pixels with M_map = 0
  double geometric_dynamic_fraction = 0.0;  ///< r_dyn of M_geo
  bool breaker_tripped = false;             ///< the circuit breaker dropped M_geo
  double mask_iou = 0.0;    ///< dynamic IoU of M_expand vs frame.reference_mask (NaN: none)
  int backtrack_views = 0;  ///< history views rendered by this keyframe's optimisation
  double time_ms = 0.0;     ///< wall time of this call
};

class Mapper {
 public:
  /// `raster` is used for every render. Every loop (renders, Adam, pruning, compaction) runs on
  /// `executor` (must outlive this). Configs must validate (checked).
  /// `tau_track` (tracking.model_min_alpha) is the tracking mask's visibility threshold, used
  /// for every stage without decoupling.
  Mapper(const MapperConfig& config, const raster::RasterConfig& raster,
         const MapBudgetConfig& budget = {}, const CompactionConfig& compaction = {},
         const MaskingConfig& masking = {}, double tau_track = 0.5, Executor& executor = serial());
  ~Mapper();

  /// Steps 1-4 above for a new keyframe. Returns what was done. `on_expanded`, if set, is
  /// called right after step 2 (e.g. to hand the grown map to tracking before optimising).
  MappingResult add_keyframe(Keyframe keyframe, const std::function<void()>& on_expanded = {});

  /// Extra optimisation iterations over the window (e.g. when idle), each a random window view
  /// plus a history view (backtracking, header). Returns the number run.
  int refine(int iterations, double budget_ms);
  /// Final refinement, once no keyframe will come: each iteration one view drawn uniformly from
  /// every keyframe held (window and history), at full weight, with no extra history view;
  /// the history's views keep their M_back. Returns the number run.
  int refine_kept(int iterations, double budget_ms);

  /// Optimisation loops stop early while *flag is true (e.g. a more urgent keyframe waits).
  /// The flag must outlive the mapper; null = never interrupted.
  void set_interrupt_flag(const std::atomic<bool>* flag) { interrupt_ = flag; }

  /// Keeps Gaussians with keep[i] != 0, remapping the optimiser state.
  void compact(const std::vector<uint8_t>& keep);  // keep: [N]
  /// Applies a general edit (map_edit.hpp); the optimiser state follows (GaussianAdam).
  void apply_edit(const MapEdit& edit);
  /// Compacts the map to at most `target` Gaussians now with the configured method.
  CompactionRun compact_to(size_t target);

  /// The cap in Gaussians now (map_budget.hpp; 0 = none).
  int64_t gaussian_cap() const;
  /// Bytes that grow with the map now (map_budget.hpp).
  MapMemory memory() const;

  /// Starts over from a saved map (e.g. a snapshot): empty window, fresh optimiser state.
  void restore(GaussianMap map);

  const GaussianMap& map() const { return map_; }
  const std::deque<Keyframe>& window() const { return window_; }
  /// Keyframes an optimisation step can view: the window's and the history's.
  size_t kept_keyframes() const { return window_.size() + history_.size(); }
  const KeyframeHistory& history() const { return history_; }
  /// The pose of keyframe `id` as mapping left it (refined by lr_pose_*): for keyframes in the
  /// window, and with refinement on for those that left it too (16 bytes + a pose each, kept
  /// for the run); none otherwise (tracking's pose stands).
  std::optional<SE3> keyframe_pose(int64_t id) const;
  bool refines_poses() const { return config_.lr_pose_m > 0.0 || config_.lr_pose_rad > 0.0; }

 private:
  struct Optimizer;  // Adam state, one moment pair per parameter array, and per-step buffers
  /// Renders `kf` (optimisation pixel subset) and returns its loss; with `apply`, also one
  /// backward pass and Adam step; without, updates the map statistics from the render.
  /// kEvaluate only measures the loss (no statistics, no step).
  enum class StepMode { kApply, kStats, kEvaluate };
  /// `backtrack_view`: with kApply, add a history view's gradients (backtrack()).
  double optimise_step(Keyframe& kf, StepMode mode, bool backtrack_view = true);
  /// The compaction target for a cap: map_budget.low_water x cap (at least 1).
  size_t low_water(int64_t cap) const;
  /// The cap after expanding from `before` Gaussians: compaction, then throttling (header).
  void enforce_budget_after_expansion(size_t before, MappingResult& result);
  int64_t expand(const Keyframe& kf);
  int64_t prune();
  /// Runs up to `iterations` steps within `budget_ms` (<= 0: no limit), keeping `reserve_ms`
  /// of the budget for work after the loop. kNewestFirst: even iterations use the newest
  /// keyframe, odd ones a random earlier one; kWindow: any window keyframe at random, both with
  /// a history view; kKept: refine_kept(). Returns the iterations run; *first_loss gets the
  /// first one's loss (if not null).
  enum class Pick { kNewestFirst, kWindow, kKept };
  int iterate(int iterations, double budget_ms, double elapsed_ms, double reserve_ms, Pick pick,
              double* first_loss);
  Keyframe& pick_keyframe(int iteration, Pick pick);
  void update_stats(const raster::RenderOutput& render);
  /// Adds the gradients of masking.backtrack_keyframes history views to the step's (header).
  void backtrack();

  MapperConfig config_;
  MapBudgetConfig budget_;
  CompactionConfig compaction_;
  MaskingConfig masking_;
  double tau_track_ = 0.5;
  Executor* executor_;  // given by the caller (core starts no threads)
  GaussianMap map_;
  std::unique_ptr<raster::Rasterizer> raster_;
  std::unique_ptr<Optimizer> adam_;
  std::deque<Keyframe> window_;
  std::vector<std::pair<int64_t, SE3>> retired_poses_;  // (id, pose) that left it (refinement on)
  KeyframeHistory history_;
  Keyframe history_view_;    // refine_kept(): the history entry being optimised (buffers reused)
  int backtrack_views_ = 0;  // history views rendered since add_keyframe() began
  double raster_bytes_per_gaussian_ = 0.0;  // largest measured (gaussian_cap())
  std::mt19937 rng_;
  const std::atomic<bool>* interrupt_ = nullptr;
};

}  // namespace splatmap
