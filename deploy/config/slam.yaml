# splatmap SLAM pipeline configuration (PipelineConfig, core/pipeline/slam_pipeline.hpp).
# Written by format_pipeline_config() (service/config/pipeline_config_file.hpp). Keys that a
# file leaves out keep their defaults, so a file may list only the values it changes.

processing:
  width: 320                           # processing width, px (height keeps the aspect); 0 = input size
  min_depth_m: 0.1                     # depth below this is invalid, metres
  max_depth_m: 5.0                     # depth beyond this is invalid, metres

tracking:
  fine_enabled: false                  # run the fine (render-and-compare) stage
  budget_ms: 70.0                      # per-frame tracking budget (render+coarse+fine), ms; <= 0 = none
  model_min_alpha: 0.5                 # model pixels with less rendered opacity are holes
  surface_model_max_steps: 30          # model: surface blend while most Gaussians took fewer mapping steps than this, else compositing (0 = always)
  lost_min_inlier_ratio: 0.7           # lost below this inlier ratio (over covered pixels)
  lost_min_coverage: 0.3               # lost when the map covers less of the frame than this
  lost_max_rms_geo_m: 0.03             # lost above this point-to-plane RMS, metres
  lost_max_jump_m: 0.3                 # lost if the pose moves further from the prediction, m
  lost_max_jump_deg: 30.0              # ... or turns further from it, degrees
  recovery_keyframes: 2                # keyframes tried per lost frame at least (>= 1)
  recovery_budget_ms: 60.0             # more keyframes are tried while this lasts, ms
  recovery_min_inlier_ratio: 0.85      # a relocalised pose needs this inlier ratio
  recovery_min_coverage: 0.6           # ... and this coverage
  reinit_after_s: 1.0                  # lost longer than this: new map segment at the last good pose, s
  recovery_max_point_distance_m: 0.25  # association distance while recovering, m
  recovery_pyramid_levels: 4           # pyramid levels while recovering
  coarse:
    pyramid_levels: 3                  # levels, each half the previous size (>= 1)
    max_iterations_per_level: 8        # Gauss-Newton iterations per level (>= 1)
    geo_sigma_m: 0.01                  # geometric residual scale (residual / sigma), metres
    photo_sigma: 0.05                  # photometric residual scale, intensity units
    photo_weight: 0.5                  # weight of the photometric term relative to geometric (>= 0)
    huber_k: 1.0                       # Huber threshold on the scaled residual
    max_point_distance_m: 0.08         # association rejected beyond this 3D distance, metres
    max_normal_depth_jump_m: 0.05      # model normals invalid across larger depth jumps, m
    min_gradient: 0.0                  # photometric pixels need |grad I_m| above this (per px)
    convergence_eps: 1.0e-4            # stop a level when |delta| (rad / m) is below this
    lm_lambda: 1.0e-4                  # Levenberg damping added to the diagonal, relative
  fine:
    half_res_iterations: 3             # iterations at half resolution, all Gaussians (>= 0)
    max_iterations: 6                  # iterations at full resolution, reliable Gaussians (>= 0)
    lr_translation_m: 2.0e-4           # Adam step for rho, metres (GS-SLAM lr_t)
    lr_rotation_rad: 5.0e-4            # Adam step for phi, radians (GS-SLAM lr_q)
    color_weight: 0.8                  # photometric weight; depth gets 1 - this (GS-SLAM 0.8)
    outlier_median_factor: 10.0        # ignore pixels with loss above this x median
    reliable_depth_eps_m: 0.05         # reliable Gaussian: |z - D_obs| below this, metres
    min_alpha: 0.5                     # pixels with rendered opacity below this are ignored
    pixel_stride: 1                    # render every n-th pixel in x and y (>= 1)

keyframes:
  max_translation_m: 0.08              # new keyframe after this much motion, metres
  max_rotation_deg: 8.0                # ... or this much rotation, degrees
  min_overlap: 0.85                    # ... or when the overlap drops below this, [0, 1]
  max_interval: 5                      # ... or after this many frames (>= 1)
  urgent_overlap: 0.5                  # below this overlap a keyframe interrupts mapping of the previous one, [0, min_overlap]

mapping:
  window_size: 8                       # keyframes in the sliding window (>= 1)
  max_iterations: 30                   # optimisation iterations per keyframe (>= 0)
  budget_ms: 250.0                     # time budget per keyframe, ms; <= 0 = no limit
  idle_refine: false                   # mapping on its own thread: while no keyframe waits, keep optimising the window (random keyframes, one iteration at a time, each published)
  final_refine_per_keyframe: 20.0      # when a finite source ends: refinement iterations (one view each, drawn from every keyframe the mapper holds: window + history) per such keyframe; 0 = off
  final_refine_budget_ms: 10000.0      # time limit of that refinement; <= 0 = no limit
  pixel_stride: 1                      # optimise on every n-th pixel in x and y (>= 1)
  color_weight: 0.8                    # L1 colour loss weight (GS-SLAM 0.8)
  depth_weight: 0.3                    # L1 depth loss weight (GS-SLAM 0.3), per metre
  isotropy_weight: 1.0                 # weight of L_iso (mapping_loss.hpp: mean over visible Gaussians of 1/2 |s_a - s_b| of the two largest std-devs, metres)
  lr_means_m: 5.0e-4                   # means, metres
  lr_log_scales: 0.03                  # log-scales
  lr_quats: 0.001                      # quaternion components
  lr_opacity_logits: 0.05              # opacity logits
  lr_sh_dc: 0.03                       # SH DC coefficients
  lr_warmup_steps: 100                 # means, colours: t-th step lr x min(1, t / this); 0 = off
  lr_pose_m: 0.0                       # keyframe pose refinement, translation, m per iteration (0 = off)
  lr_pose_rad: 0.0                     # keyframe pose refinement, rotation, rad per iteration (0 = off)
  seed_pixel_stride: 2                 # expansion samples every n-th pixel (>= 1)
  seed_scale_factor: 0.5               # new Gaussian in-plane std-dev on the image as a fraction of the seeding grid spacing (seed_pixel_stride px)
  seed_surfels: true                   # seeds are flat discs on the local depth surface (false: spheres)
  seed_thickness_ratio: 0.1            # surfel std-dev along its normal / in-plane, (0, 1]
  seed_opacity: 0.95                   # opacity of new Gaussians, (0, 1)
  seed_smoothing_inv_m: 0.005          # seed depth bilateral range sigma, 1/m (0 = off)
  seed_missing_depth: true             # also seed holes without observed depth (row-nearest depth)
  expand_min_alpha: 0.5                # render opacity below this = hole
  expand_depth_error_m: 0.05           # observed surface in front of the render by more = new
  expand_color_error: 0.3              # mean |colour error| above this (with depth agreeing within expand_depth_error_m) also seeds
  prune_min_opacity: 0.05              # Gaussians more transparent than this are removed
  prune_max_scale_m: 0.15              # Gaussians with a std-dev larger than this are removed
  prune_free_space_m: 0.05             # floater: centre this far in front of observed depth
  prune_free_space_votes: 2            # ... in at least this many window keyframes (>= 1)
  seed: 7                              # random keyframe choice (deterministic)

map_budget:
  max_gaussians: 150000                # cap on the map's Gaussians; 0 = none
  max_bytes: 0                         # cap on the bytes that grow with the map; 0 = none
  high_water: 0.9                      # compaction starts at this fraction of the cap, (0, 1]
  low_water: 0.7                       # ... and compacts down to this fraction, (0, high_water)

compaction:
  method: masc                         # masc, random, opacity, kmeans or none
  merge_covariance: moments            # moments or barycenter
  knn: 10                              # neighbours per Gaussian in the topology graph (k_nn)
  landmark_fraction: 0.02              # Nystrom landmarks as a fraction of the map (m / N)
  max_landmarks: 512                   # ... at most this many (>= 2)
  anchor_neighbors: 4                  # landmarks each Gaussian connects to (>= 1)
  embedding_dims: 8                    # spectral coordinates (1 .. 16)
  sigma_geo: 3.0                       # SKL bandwidth sigma_geo (MASC Eq. 5)
  sigma_app: 0.1                       # colour bandwidth sigma_app, RGB 0..1 (MASC Eq. 5)
  spectral_weight: 1.0                 # weight of the spectral distance in the merge cost
  importance_weight: 1.0               # merge cost x (1 - w + w x pair importance / mean), [0, 1]
  max_merge_exponent: 8.0              # pairs with a larger Eq. 5 exponent never merge
  max_group_size: 8                    # Gaussians merged into one at most (>= 2)
  kmeans_iterations: 4                 # Lloyd iterations of the kmeans baseline (>= 1)
  max_opacity: 0.99                    # merged opacity is clamped to this, (0, 1)
  seed: 11                             # random choices (deterministic)

masking:
  enabled: true                        # false: no mask at all (every pixel static, semantic prior ignored)
  semantic: "recording"                # M_sem: none, recording, bus, onnx:PATH or hog
  onnx_threshold: 0.5                  # model output above this = dynamic, (0, 1)
  dilation_px: 4                       # Eq. 2: square kernel of radius this, processing px (0 = off)
  tau_map: 0.2                         # Eq. 7/13 visibility: render opacity above this, [0, 1)
  tau_geo_m: 0.15                      # Eq. 5 depth consistency threshold, metres (> 0)
  tau_break: 0.5                       # Eq. 7 circuit breaker: geometric mask off above this dynamic fraction, (0, 1]
  geometric: true                      # Eq. 3-5 geometric mask over the keyframe window
  visibility: true                     # M_vis in the mapping and backtracking masks
  decoupled: true                      # false: every stage takes the tracking mask (ablation)
  backtrack_keyframes: 4               # |K_rand|, historical keyframes per mapping step (0 = off)
  backtrack_weight: 1.0                # lambda_back (Eq. 15), >= 0
  history_size: 32                     # keyframes kept beyond the window (uniform sample), >= 0
  backtrack_pixel_stride: 2            # history views render every n-th pixel in x and y (>= 1)

raster:
  near_m: 0.01                         # Gaussians with camera z below this are culled, metres
  low_pass_px2: 0.3                    # EWA low-pass: added to the 2D covariance diagonal, px^2
  alpha_min: 0.003921569               # contributions with smaller alpha are skipped
  alpha_max: 0.99                      # alpha is clamped to at most this
  transmittance_min: 1.0e-4            # stop compositing a pixel below this transmittance
  kernel: auto                         # pixel loops: auto (avx2 where the CPU has it), portable or avx2
  blend: composite                     # Gaussians on a pixel: composite (3DGS alpha compositing in depth order) or surface (each pixel's front surface, order-independent)

tracking_threads: 1                    # threads the service gives the tracking side (>= 1)
mapping_threads: 1                     # threads the service gives the mapping side (>= 1)
