#pragma once
// The pipeline's YAML configuration file: the one place that reads it (core never reads files).
// Keys mirror PipelineConfig's members, nested like the structs:
//   processing:
//     width: 320
//   tracking:
//     budget_ms: 70.0
//     coarse:
//       pyramid_levels: 3
// Keys absent from a file keep the base value (the struct defaults unless given), so a file may
// list only what it changes. Every field is listed once, in visit_pipeline_config_fields() below;
// parsing and printing both walk that table (service/config/yaml_fields.hpp), and a test checks
// it against the structs' headers.

#include <array>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <type_traits>

#include "core/common/status.hpp"
#include "core/pipeline/slam_pipeline.hpp"
#include "service/config/yaml_fields.hpp"

namespace splatmap {

/// The YAML spellings of the compaction enums (found by the loader through config_enum_names).
inline constexpr std::array<std::pair<CompactionMethod, std::string_view>, 5>
    kCompactionMethodNames = {{
        {CompactionMethod::kMasc, "masc"},
        {CompactionMethod::kRandom, "random"},
        {CompactionMethod::kOpacity, "opacity"},
        {CompactionMethod::kKmeans, "kmeans"},
        {CompactionMethod::kNone, "none"},
    }};
constexpr const auto& config_enum_names(CompactionMethod) { return kCompactionMethodNames; }
inline constexpr std::array<std::pair<MergeCovariance, std::string_view>, 2> kMergeCovarianceNames =
    {{
        {MergeCovariance::kMomentMatch, "moments"},
        {MergeCovariance::kBarycenter, "barycenter"},
    }};
constexpr const auto& config_enum_names(MergeCovariance) { return kMergeCovarianceNames; }
inline constexpr std::array<std::pair<raster::TileKernel, std::string_view>, 3> kTileKernelNames = {
    {
        {raster::TileKernel::kAuto, "auto"},
        {raster::TileKernel::kPortable, "portable"},
        {raster::TileKernel::kAvx2, "avx2"},
    }};
inline constexpr std::array<std::pair<raster::Blend, std::string_view>, 2> kBlendNames = {{
    {raster::Blend::kComposite, "composite"},
    {raster::Blend::kSurface, "surface"},
}};
namespace raster {  // found by argument-dependent lookup, like the overloads above
constexpr const auto& config_enum_names(TileKernel) { return kTileKernelNames; }
constexpr const auto& config_enum_names(Blend) { return kBlendNames; }
}  // namespace raster

/// Fields of the structs that the file does not hold, each with the reason (none today).
inline constexpr std::array<UnlistedConfigField, 0> kUnlistedConfigFields = {};

/// Calls v(dotted_name, field, doc) for every field of `c`, grouped by section (the order of
/// the printed file). `doc` is the field's `///` comment in its struct. C is PipelineConfig or
/// const PipelineConfig; field types: int, int64_t, uint32_t, bool, float, double, enums.
template <class C, class Visitor>
requires std::same_as<std::remove_const_t<C>, PipelineConfig>
void visit_pipeline_config_fields(C& c, Visitor&& v) {
  // ProcessingConfig, core/frame/processed_frame.hpp
  v("processing.width", c.processing.width,
    "processing width, px (height keeps the aspect); 0 = input size");
  v("processing.min_depth_m", c.processing.min_depth_m, "depth below this is invalid, metres");
  v("processing.max_depth_m", c.processing.max_depth_m, "depth beyond this is invalid, metres");
  // TrackerConfig, core/tracking/tracker.hpp
  v("tracking.fine_enabled", c.tracking.fine_enabled, "run the fine (render-and-compare) stage");
  v("tracking.budget_ms", c.tracking.budget_ms,
    "per-frame tracking budget (render+coarse+fine), ms; <= 0 = none");
  v("tracking.model_min_alpha", c.tracking.model_min_alpha,
    "model pixels with less rendered opacity are holes");
  v("tracking.surface_model_max_steps", c.tracking.surface_model_max_steps,
    "model: surface blend while most Gaussians took fewer mapping steps than this, else "
    "compositing (0 = always)");
  v("tracking.lost_min_inlier_ratio", c.tracking.lost_min_inlier_ratio,
    "lost below this inlier ratio (over covered pixels)");
  v("tracking.lost_min_coverage", c.tracking.lost_min_coverage,
    "lost when the map covers less of the frame than this");
  v("tracking.lost_max_rms_geo_m", c.tracking.lost_max_rms_geo_m,
    "lost above this point-to-plane RMS, metres");
  v("tracking.lost_max_jump_m", c.tracking.lost_max_jump_m,
    "lost if the pose moves further from the prediction, m");
  v("tracking.lost_max_jump_deg", c.tracking.lost_max_jump_deg,
    "... or turns further from it, degrees");
  v("tracking.recovery_keyframes", c.tracking.recovery_keyframes,
    "keyframes tried per lost frame at least (>= 1)");
  v("tracking.recovery_budget_ms", c.tracking.recovery_budget_ms,
    "more keyframes are tried while this lasts, ms");
  v("tracking.recovery_min_inlier_ratio", c.tracking.recovery_min_inlier_ratio,
    "a relocalised pose needs this inlier ratio");
  v("tracking.recovery_min_coverage", c.tracking.recovery_min_coverage, "... and this coverage");
  v("tracking.reinit_after_s", c.tracking.reinit_after_s,
    "lost longer than this: new map segment at the last good pose, s");
  v("tracking.recovery_max_point_distance_m", c.tracking.recovery_max_point_distance_m,
    "association distance while recovering, m");
  v("tracking.recovery_pyramid_levels", c.tracking.recovery_pyramid_levels,
    "pyramid levels while recovering");
  // CoarseTrackerConfig, core/tracking/coarse_tracker.hpp
  v("tracking.coarse.pyramid_levels", c.tracking.coarse.pyramid_levels,
    "levels, each half the previous size (>= 1)");
  v("tracking.coarse.max_iterations_per_level", c.tracking.coarse.max_iterations_per_level,
    "Gauss-Newton iterations per level (>= 1)");
  v("tracking.coarse.geo_sigma_m", c.tracking.coarse.geo_sigma_m,
    "geometric residual scale (residual / sigma), metres");
  v("tracking.coarse.photo_sigma", c.tracking.coarse.photo_sigma,
    "photometric residual scale, intensity units");
  v("tracking.coarse.photo_weight", c.tracking.coarse.photo_weight,
    "weight of the photometric term relative to geometric (>= 0)");
  v("tracking.coarse.huber_k", c.tracking.coarse.huber_k, "Huber threshold on the scaled residual");
  v("tracking.coarse.max_point_distance_m", c.tracking.coarse.max_point_distance_m,
    "association rejected beyond this 3D distance, metres");
  v("tracking.coarse.max_normal_depth_jump_m", c.tracking.coarse.max_normal_depth_jump_m,
    "model normals invalid across larger depth jumps, m");
  v("tracking.coarse.min_gradient", c.tracking.coarse.min_gradient,
    "photometric pixels need |grad I_m| above this (per px)");
  v("tracking.coarse.convergence_eps", c.tracking.coarse.convergence_eps,
    "stop a level when |delta| (rad / m) is below this");
  v("tracking.coarse.lm_lambda", c.tracking.coarse.lm_lambda,
    "Levenberg damping added to the diagonal, relative");
  // FineTrackerConfig, core/tracking/fine_tracker.hpp
  v("tracking.fine.half_res_iterations", c.tracking.fine.half_res_iterations,
    "iterations at half resolution, all Gaussians (>= 0)");
  v("tracking.fine.max_iterations", c.tracking.fine.max_iterations,
    "iterations at full resolution, reliable Gaussians (>= 0)");
  v("tracking.fine.lr_translation_m", c.tracking.fine.lr_translation_m,
    "Adam step for rho, metres (GS-SLAM lr_t)");
  v("tracking.fine.lr_rotation_rad", c.tracking.fine.lr_rotation_rad,
    "Adam step for phi, radians (GS-SLAM lr_q)");
  v("tracking.fine.color_weight", c.tracking.fine.color_weight,
    "photometric weight; depth gets 1 - this (GS-SLAM 0.8)");
  v("tracking.fine.outlier_median_factor", c.tracking.fine.outlier_median_factor,
    "ignore pixels with loss above this x median");
  v("tracking.fine.reliable_depth_eps_m", c.tracking.fine.reliable_depth_eps_m,
    "reliable Gaussian: |z - D_obs| below this, metres");
  v("tracking.fine.min_alpha", c.tracking.fine.min_alpha,
    "pixels with rendered opacity below this are ignored");
  v("tracking.fine.pixel_stride", c.tracking.fine.pixel_stride,
    "render every n-th pixel in x and y (>= 1)");
  // KeyframeConfig, core/pipeline/keyframe_selector.hpp
  v("keyframes.max_translation_m", c.keyframes.max_translation_m,
    "new keyframe after this much motion, metres");
  v("keyframes.max_rotation_deg", c.keyframes.max_rotation_deg,
    "... or this much rotation, degrees");
  v("keyframes.min_overlap", c.keyframes.min_overlap,
    "... or when the overlap drops below this, [0, 1]");
  v("keyframes.max_interval", c.keyframes.max_interval, "... or after this many frames (>= 1)");
  v("keyframes.urgent_overlap", c.keyframes.urgent_overlap,
    "below this overlap a keyframe interrupts mapping of the previous one, [0, min_overlap]");
  // MapperConfig, core/mapping/mapper.hpp
  v("mapping.window_size", c.mapping.window_size, "keyframes in the sliding window (>= 1)");
  v("mapping.max_iterations", c.mapping.max_iterations,
    "optimisation iterations per keyframe (>= 0)");
  v("mapping.budget_ms", c.mapping.budget_ms, "time budget per keyframe, ms; <= 0 = no limit");
  v("mapping.idle_refine", c.mapping.idle_refine,
    "mapping on its own thread: while no keyframe waits, keep optimising the window (random "
    "keyframes, one iteration at a time, each published)");
  v("mapping.final_refine_per_keyframe", c.mapping.final_refine_per_keyframe,
    "when a finite source ends: refinement iterations (one view each, drawn from every keyframe "
    "the mapper holds: window + history) per such keyframe; 0 = off");
  v("mapping.final_refine_budget_ms", c.mapping.final_refine_budget_ms,
    "time limit of that refinement; <= 0 = no limit");
  v("mapping.pixel_stride", c.mapping.pixel_stride,
    "optimise on every n-th pixel in x and y (>= 1)");
  v("mapping.color_weight", c.mapping.color_weight, "L1 colour loss weight (GS-SLAM 0.8)");
  v("mapping.depth_weight", c.mapping.depth_weight,
    "L1 depth loss weight (GS-SLAM 0.3), per metre");
  v("mapping.isotropy_weight", c.mapping.isotropy_weight,
    "weight of L_iso (mapping_loss.hpp: mean over visible Gaussians of 1/2 |s_a - s_b| of the "
    "two largest std-devs, metres)");
  v("mapping.lr_means_m", c.mapping.lr_means_m, "means, metres");
  v("mapping.lr_log_scales", c.mapping.lr_log_scales, "log-scales");
  v("mapping.lr_quats", c.mapping.lr_quats, "quaternion components");
  v("mapping.lr_opacity_logits", c.mapping.lr_opacity_logits, "opacity logits");
  v("mapping.lr_sh_dc", c.mapping.lr_sh_dc, "SH DC coefficients");
  v("mapping.lr_warmup_steps", c.mapping.lr_warmup_steps,
    "means, colours: t-th step lr x min(1, t / this); 0 = off");
  v("mapping.lr_pose_m", c.mapping.lr_pose_m,
    "keyframe pose refinement, translation, m per iteration (0 = off)");
  v("mapping.lr_pose_rad", c.mapping.lr_pose_rad,
    "keyframe pose refinement, rotation, rad per iteration (0 = off)");
  v("mapping.seed_pixel_stride", c.mapping.seed_pixel_stride,
    "expansion samples every n-th pixel (>= 1)");
  v("mapping.seed_scale_factor", c.mapping.seed_scale_factor,
    "new Gaussian in-plane std-dev on the image as a fraction of the seeding grid spacing "
    "(seed_pixel_stride px)");
  v("mapping.seed_surfels", c.mapping.seed_surfels,
    "seeds are flat discs on the local depth surface (false: spheres)");
  v("mapping.seed_thickness_ratio", c.mapping.seed_thickness_ratio,
    "surfel std-dev along its normal / in-plane, (0, 1]");
  v("mapping.seed_opacity", c.mapping.seed_opacity, "opacity of new Gaussians, (0, 1)");
  v("mapping.seed_smoothing_inv_m", c.mapping.seed_smoothing_inv_m,
    "seed depth bilateral range sigma, 1/m (0 = off)");
  v("mapping.seed_missing_depth", c.mapping.seed_missing_depth,
    "also seed holes without observed depth (row-nearest depth)");
  v("mapping.expand_min_alpha", c.mapping.expand_min_alpha, "render opacity below this = hole");
  v("mapping.expand_depth_error_m", c.mapping.expand_depth_error_m,
    "observed surface in front of the render by more = new");
  v("mapping.expand_color_error", c.mapping.expand_color_error,
    "mean |colour error| above this (with depth agreeing within expand_depth_error_m) also "
    "seeds");
  v("mapping.prune_min_opacity", c.mapping.prune_min_opacity,
    "Gaussians more transparent than this are removed");
  v("mapping.prune_max_scale_m", c.mapping.prune_max_scale_m,
    "Gaussians with a std-dev larger than this are removed");
  v("mapping.prune_free_space_m", c.mapping.prune_free_space_m,
    "floater: centre this far in front of observed depth");
  v("mapping.prune_free_space_votes", c.mapping.prune_free_space_votes,
    "... in at least this many window keyframes (>= 1)");
  v("mapping.seed", c.mapping.seed, "random keyframe choice (deterministic)");
  // MapBudgetConfig, core/mapping/map_budget.hpp
  v("map_budget.max_gaussians", c.map_budget.max_gaussians, "cap on the map's Gaussians; 0 = none");
  v("map_budget.max_bytes", c.map_budget.max_bytes,
    "cap on the bytes that grow with the map; 0 = none");
  v("map_budget.high_water", c.map_budget.high_water,
    "compaction starts at this fraction of the cap, (0, 1]");
  v("map_budget.low_water", c.map_budget.low_water,
    "... and compacts down to this fraction, (0, high_water)");
  // CompactionConfig, core/compaction/compaction.hpp
  v("compaction.method", c.compaction.method, "masc, random, opacity, kmeans or none");
  v("compaction.merge_covariance", c.compaction.merge_covariance, "moments or barycenter");
  v("compaction.knn", c.compaction.knn, "neighbours per Gaussian in the topology graph (k_nn)");
  v("compaction.landmark_fraction", c.compaction.landmark_fraction,
    "Nystrom landmarks as a fraction of the map (m / N)");
  v("compaction.max_landmarks", c.compaction.max_landmarks, "... at most this many (>= 2)");
  v("compaction.anchor_neighbors", c.compaction.anchor_neighbors,
    "landmarks each Gaussian connects to (>= 1)");
  v("compaction.embedding_dims", c.compaction.embedding_dims, "spectral coordinates (1 .. 16)");
  v("compaction.sigma_geo", c.compaction.sigma_geo, "SKL bandwidth sigma_geo (MASC Eq. 5)");
  v("compaction.sigma_app", c.compaction.sigma_app,
    "colour bandwidth sigma_app, RGB 0..1 (MASC Eq. 5)");
  v("compaction.spectral_weight", c.compaction.spectral_weight,
    "weight of the spectral distance in the merge cost");
  v("compaction.importance_weight", c.compaction.importance_weight,
    "merge cost x (1 - w + w x pair importance / mean), [0, 1]");
  v("compaction.max_merge_exponent", c.compaction.max_merge_exponent,
    "pairs with a larger Eq. 5 exponent never merge");
  v("compaction.max_group_size", c.compaction.max_group_size,
    "Gaussians merged into one at most (>= 2)");
  v("compaction.kmeans_iterations", c.compaction.kmeans_iterations,
    "Lloyd iterations of the kmeans baseline (>= 1)");
  v("compaction.max_opacity", c.compaction.max_opacity,
    "merged opacity is clamped to this, (0, 1)");
  v("compaction.seed", c.compaction.seed, "random choices (deterministic)");
  // MaskingConfig, core/masking/masking_config.hpp
  v("masking.enabled", c.masking.enabled,
    "false: no mask at all (every pixel static, semantic prior ignored)");
  v("masking.semantic", c.masking.semantic, "M_sem: none, recording, bus, onnx:PATH or hog");
  v("masking.onnx_threshold", c.masking.onnx_threshold,
    "model output above this = dynamic, (0, 1)");
  v("masking.dilation_px", c.masking.dilation_px,
    "Eq. 2: square kernel of radius this, processing px (0 = off)");
  v("masking.tau_map", c.masking.tau_map, "Eq. 7/13 visibility: render opacity above this, [0, 1)");
  v("masking.tau_geo_m", c.masking.tau_geo_m, "Eq. 5 depth consistency threshold, metres (> 0)");
  v("masking.tau_break", c.masking.tau_break,
    "Eq. 7 circuit breaker: geometric mask off above this dynamic fraction, (0, 1]");
  v("masking.geometric", c.masking.geometric, "Eq. 3-5 geometric mask over the keyframe window");
  v("masking.visibility", c.masking.visibility, "M_vis in the mapping and backtracking masks");
  v("masking.decoupled", c.masking.decoupled,
    "false: every stage takes the tracking mask (ablation)");
  v("masking.backtrack_keyframes", c.masking.backtrack_keyframes,
    "|K_rand|, historical keyframes per mapping step (0 = off)");
  v("masking.backtrack_weight", c.masking.backtrack_weight, "lambda_back (Eq. 15), >= 0");
  v("masking.history_size", c.masking.history_size,
    "keyframes kept beyond the window (uniform sample), >= 0");
  v("masking.backtrack_pixel_stride", c.masking.backtrack_pixel_stride,
    "history views render every n-th pixel in x and y (>= 1)");
  // raster::RasterConfig, core/raster/rasterizer.hpp
  v("raster.near_m", c.raster.near_m, "Gaussians with camera z below this are culled, metres");
  v("raster.low_pass_px2", c.raster.low_pass_px2,
    "EWA low-pass: added to the 2D covariance diagonal, px^2");
  v("raster.alpha_min", c.raster.alpha_min, "contributions with smaller alpha are skipped");
  v("raster.alpha_max", c.raster.alpha_max, "alpha is clamped to at most this");
  v("raster.transmittance_min", c.raster.transmittance_min,
    "stop compositing a pixel below this transmittance");
  v("raster.kernel", c.raster.kernel,
    "pixel loops: auto (avx2 where the CPU has it), portable or avx2");
  v("raster.blend", c.raster.blend,
    "Gaussians on a pixel: composite (3DGS alpha compositing in depth order) or surface (each "
    "pixel's front surface, order-independent)");
  // PipelineConfig, core/pipeline/slam_pipeline.hpp
  v("tracking_threads", c.tracking_threads, "threads the service gives the tracking side (>= 1)");
  v("mapping_threads", c.mapping_threads, "threads the service gives the mapping side (>= 1)");
}

/// Parses YAML text over `base`: keys present replace base's values, absent ones keep them.
/// Errors (kParseError): YAML syntax (with line and column), "unknown key tracking.coarse.foo",
/// "duplicate key ...", "tracking.budget_ms: expected a number, got 'fast'". The result is then
/// validated and PipelineConfig::validate()'s error (kInvalidArgument) is returned as is.
Result<PipelineConfig> parse_pipeline_config(const std::string& yaml_text,
                                             PipelineConfig base = {});

/// Reads and parses a file over the defaults; every error names the path.
Result<PipelineConfig> load_pipeline_config_file(const std::filesystem::path& path);

/// YAML text of every field with its value and doc comment, nested as the parser expects;
/// parse_pipeline_config(format_pipeline_config(c)) gives c back exactly.
std::string format_pipeline_config(const PipelineConfig& config);

}  // namespace splatmap
