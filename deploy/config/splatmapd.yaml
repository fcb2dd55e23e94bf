# splatmapd configuration (DaemonConfig, service/daemon/daemon_config.hpp).
# Written by format_daemon_config() (service/config/daemon_config_file.hpp). Keys that a
# file leaves out keep their defaults, so a file may list only the values it changes.
# Strings are double-quoted; source.tum.depth_factor: null means unset.

source:
  spec: "synthetic"                             # which source: synthetic, tum:PATH, replica:PATH
  pacing:
    real_time: true                             # true: deliver frames at their timestamps' spacing; false: as fast as the source reads.
    speed: 1.0                                  # Playback speed in real-time mode (2 = twice as fast as recorded); must be > 0.
  tum:
    max_dt_s: 0.02                              # Largest |t_rgb - t_depth| when pairing rgb.txt with depth.txt, seconds.
    depth_factor: null                          # Depth PNG units per metre; unset: camera.yaml's depth_factor if given, else 5000 (TUM).
    intrinsics: "auto"                          # "auto": camera.yaml in the folder, else the preset named by a "freiburg1/2/3" folder name; "fr1", "fr2", "fr3": TUM's published intrinsics. Ignored when `camera` is set.
    undistort: true                             # Remove lens distortion (colour bilinear, depth and mask nearest) when the camera has any; frames then carry the undistorted camera.
  replica:
    rate_hz: 30.0                               # Frame rate used to stamp frames (t = index / rate_hz), Hz.
  camera:
    width: 640                                  # colour width, px
    height: 480                                 # colour height, px
    fps: 30.0                                   # frame rate asked for, Hz
    color_format: "auto"                        # auto (rgb24, yuyv, mjpg, bgr24 in that order), or one
    color_device: "/dev/video4"                 # V4L2 colour node (v4l2:COLOR overrides)
    depth_device: "/dev/video2"                 # V4L2 Z16 depth node (v4l2:COLOR,DEPTH overrides)
    depth_width: 0                              # depth width, px (0 = the colour width)
    depth_height: 0                             # depth height, px (0 = the colour height)
    depth_unit_m: 0.001                         # metres per Z16 unit (RealSense D4xx: 0.001)
    pair_tolerance_s: 0.015                     # largest colour/depth timestamp difference of a pair, s
    depth_registered: true                      # depth already in the colour camera's frame (aligned)
    color_intrinsics: ""                        # "fx,fy,cx,cy" of the colour camera ("" = driver default)
    depth_intrinsics: ""                        # "fx,fy,cx,cy" of the depth camera (unregistered only)
    depth_to_color: "0,0,0,0,0,0,1"             # depth camera to colour camera "tx,ty,tz,qx,qy,qz,qw" (metres; unregistered only)
    read_timeout_ms: 1000                       # a stream silent this long counts as stalled, ms
    reconnect_initial_s: 0.5                    # first wait before reopening a vanished device, s
    reconnect_max_s: 8.0                        # the wait doubles up to this, s
    on_absent: "exit"                           # device missing at start: exit (error) or retry
    playback_speed: 1.0                         # openni2 .oni files: 1 = real time, 2 = twice; 0 = no waiting
  synthetic:
    num_frames: 300                             # frames delivered before kEnd
    first_frame: 0                              # index of the first frame delivered (e.g. to continue a stopped run)
    rate_hz: 30.0                               # frame rate, Hz; frame i has t_s = i / rate_hz
    seed: 1                                     # seed of textures, colours and noise (same seed = same bytes)
    num_threads: 2                              # threads used to render one frame (parallel_for)
    moving_object: false                        # add a person-sized box walking across the room; mask = 255 on it
    person_approach: false                      # with moving_object: the person walks up to the camera instead and fills most of the view (t 1-9 s)
    depth_noise: false                          # Kinect-like sensor model: axial noise, holes, colour noise
    quantize_disparity: false                   # with depth_noise: round depth to disparity steps
    disparity_baseline_m: 0.075                 # projector-camera baseline for quantisation, metres
    disparity_step_px: 0.125                    # disparity quantum, pixels (Kinect v1: 1/8)
    max_range_m: 8.0                            # with depth_noise: depth beyond this is invalid (0), metres
    edge_jump_rel: 0.04                         # with depth_noise: hole where a 4-neighbour's depth differs by more than this fraction of the depth (discontinuity)
    grazing_cos_min: 0.2                        # with depth_noise: hole where |cos(ray, normal)| < this
    dropout_blobs: 25                           # with depth_noise: random round holes per frame
    dropout_radius_px: 4.0                      # with depth_noise: largest dropout radius, pixels (>= 1)
    color_noise_sigma: 1.5                      # with depth_noise: colour noise std-dev, 8-bit levels

on_source_end: exit                             # what to do at the end of a finite source: exit, idle or loop

runner:
  async_mapping: true                           # mapping on its own thread (false: in turn, deterministic)
  drop_frames: true                             # live source: drop the oldest queued frame instead of waiting
  frame_queue: 2                                # capture -> tracking queue capacity (>= 1)
  keyframe_queue: 2                             # tracking -> mapping queue capacity (>= 1); oldest dropped
  max_frames: -1                                # stop after this many frames read (-1 = all)

pipeline:
  processing:
    width: 320                                  # processing width, px (height keeps the aspect); 0 = input size
    min_depth_m: 0.1                            # depth below this is invalid, metres
    max_depth_m: 5.0                            # depth beyond this is invalid, metres
  tracking:
    fine_enabled: false                         # run the fine (render-and-compare) stage
    budget_ms: 70.0                             # per-frame tracking budget (render+coarse+fine), ms; <= 0 = none
    model_min_alpha: 0.5                        # model pixels with less rendered opacity are holes
    surface_model_max_steps: 30                 # model: surface blend while most Gaussians took fewer mapping steps than this, else compositing (0 = always)
    lost_min_inlier_ratio: 0.7                  # lost below this inlier ratio (over covered pixels)
    lost_min_coverage: 0.3                      # lost when the map covers less of the frame than this
    lost_max_rms_geo_m: 0.03                    # lost above this point-to-plane RMS, metres
    lost_max_jump_m: 0.3                        # lost if the pose moves further from the prediction, m
    lost_max_jump_deg: 30.0                     # ... or turns further from it, degrees
    recovery_keyframes: 2                       # keyframes tried per lost frame at least (>= 1)
    recovery_budget_ms: 60.0                    # more keyframes are tried while this lasts, ms
    recovery_min_inlier_ratio: 0.85             # a relocalised pose needs this inlier ratio
    recovery_min_coverage: 0.6                  # ... and this coverage
    reinit_after_s: 1.0                         # lost longer than this: new map segment at the last good pose, s
    recovery_max_point_distance_m: 0.25         # association distance while recovering, m
    recovery_pyramid_levels: 4                  # pyramid levels while recovering
    coarse:
      pyramid_levels: 3                         # levels, each half the previous size (>= 1)
      max_iterations_per_level: 8               # Gauss-Newton iterations per level (>= 1)
      geo_sigma_m: 0.01                         # geometric residual scale (residual / sigma), metres
      photo_sigma: 0.05                         # photometric residual scale, intensity units
      photo_weight: 0.5                         # weight of the photometric term relative to geometric (>= 0)
      huber_k: 1.0                              # Huber threshold on the scaled residual
      max_point_distance_m: 0.08                # association rejected beyond this 3D distance, metres
      max_normal_depth_jump_m: 0.05             # model normals invalid across larger depth jumps, m
      min_gradient: 0.0                         # photometric pixels need |grad I_m| above this (per px)
      convergence_eps: 1.0e-4                   # stop a level when |delta| (rad / m) is below this
      lm_lambda: 1.0e-4                         # Levenberg damping added to the diagonal, relative
    fine:
      half_res_iterations: 3                    # iterations at half resolution, all Gaussians (>= 0)
      max_iterations: 6                         # iterations at full resolution, reliable Gaussians (>= 0)
      lr_translation_m: 2.0e-4                  # Adam step for rho, metres (GS-SLAM lr_t)
      lr_rotation_rad: 5.0e-4                   # Adam step for phi, radians (GS-SLAM lr_q)
      color_weight: 0.8                         # photometric weight; depth gets 1 - this (GS-SLAM 0.8)
      outlier_median_factor: 10.0               # ignore pixels with loss above this x median
      reliable_depth_eps_m: 0.05                # reliable Gaussian: |z - D_obs| below this, metres
      min_alpha: 0.5                            # pixels with rendered opacity below this are ignored
      pixel_stride: 1                           # render every n-th pixel in x and y (>= 1)
  keyframes:
    max_translation_m: 0.08                     # new keyframe after this much motion, metres
    max_rotation_deg: 8.0                       # ... or this much rotation, degrees
    min_overlap: 0.85                           # ... or when the overlap drops below this, [0, 1]
    max_interval: 5                             # ... or after this many frames (>= 1)
    urgent_overlap: 0.5                         # below this overlap a keyframe interrupts mapping of the previous one, [0, min_overlap]
  mapping:
    window_size: 8                              # keyframes in the sliding window (>= 1)
    max_iterations: 30                          # optimisation iterations per keyframe (>= 0)
    budget_ms: 250.0                            # time budget per keyframe, ms; <= 0 = no limit
    idle_refine: false                          # mapping on its own thread: while no keyframe waits, keep optimising the window (random keyframes, one iteration at a time, each published)
    final_refine_per_keyframe: 20.0             # when a finite source ends: refinement iterations (one view each, drawn from every keyframe the mapper holds: window + history) per such keyframe; 0 = off
    final_refine_budget_ms: 10000.0             # time limit of that refinement; <= 0 = no limit
    pixel_stride: 1                             # optimise on every n-th pixel in x and y (>= 1)
    color_weight: 0.8                           # L1 colour loss weight (GS-SLAM 0.8)
    depth_weight: 0.3                           # L1 depth loss weight (GS-SLAM 0.3), per metre
    isotropy_weight: 1.0                        # weight of L_iso (mapping_loss.hpp: mean over visible Gaussians of 1/2 |s_a - s_b| of the two largest std-devs, metres)
    lr_means_m: 5.0e-4                          # means, metres
    lr_log_scales: 0.03                         # log-scales
    lr_quats: 0.001                             # quaternion components
    lr_opacity_logits: 0.05                     # opacity logits
    lr_sh_dc: 0.03                              # SH DC coefficients
    lr_warmup_steps: 100                        # means, colours: t-th step lr x min(1, t / this); 0 = off
    lr_pose_m: 0.0                              # keyframe pose refinement, translation, m per iteration (0 = off)
    lr_pose_rad: 0.0                            # keyframe pose refinement, rotation, rad per iteration (0 = off)
    seed_pixel_stride: 2                        # expansion samples every n-th pixel (>= 1)
    seed_scale_factor: 0.5                      # new Gaussian in-plane std-dev on the image as a fraction of the seeding grid spacing (seed_pixel_stride px)
    seed_surfels: true                          # seeds are flat discs on the local depth surface (false: spheres)
    seed_thickness_ratio: 0.1                   # surfel std-dev along its normal / in-plane, (0, 1]
    seed_opacity: 0.95                          # opacity of new Gaussians, (0, 1)
    seed_smoothing_inv_m: 0.005                 # seed depth bilateral range sigma, 1/m (0 = off)
    seed_missing_depth: true                    # also seed holes without observed depth (row-nearest depth)
    expand_min_alpha: 0.5                       # render opacity below this = hole
    expand_depth_error_m: 0.05                  # observed surface in front of the render by more = new
    expand_color_error: 0.3                     # mean |colour error| above this (with depth agreeing within expand_depth_error_m) also seeds
    prune_min_opacity: 0.05                     # Gaussians more transparent than this are removed
    prune_max_scale_m: 0.15                     # Gaussians with a std-dev larger than this are removed
    prune_free_space_m: 0.05                    # floater: centre this far in front of observed depth
    prune_free_space_votes: 2                   # ... in at least this many window keyframes (>= 1)
    seed: 7                                     # random keyframe choice (deterministic)
  map_budget:
    max_gaussians: 150000                       # cap on the map's Gaussians; 0 = none
    max_bytes: 0                                # cap on the bytes that grow with the map; 0 = none
    high_water: 0.9                             # compaction starts at this fraction of the cap, (0, 1]
    low_water: 0.7                              # ... and compacts down to this fraction, (0, high_water)
  compaction:
    method: masc                                # masc, random, opacity, kmeans or none
    merge_covariance: moments                   # moments or barycenter
    knn: 10                                     # neighbours per Gaussian in the topology graph (k_nn)
    landmark_fraction: 0.02                     # Nystrom landmarks as a fraction of the map (m / N)
    max_landmarks: 512                          # ... at most this many (>= 2)
    anchor_neighbors: 4                         # landmarks each Gaussian connects to (>= 1)
    embedding_dims: 8                           # spectral coordinates (1 .. 16)
    sigma_geo: 3.0                              # SKL bandwidth sigma_geo (MASC Eq. 5)
    sigma_app: 0.1                              # colour bandwidth sigma_app, RGB 0..1 (MASC Eq. 5)
    spectral_weight: 1.0                        # weight of the spectral distance in the merge cost
    importance_weight: 1.0                      # merge cost x (1 - w + w x pair importance / mean), [0, 1]
    max_merge_exponent: 8.0                     # pairs with a larger Eq. 5 exponent never merge
    max_group_size: 8                           # Gaussians merged into one at most (>= 2)
    kmeans_iterations: 4                        # Lloyd iterations of the kmeans baseline (>= 1)
    max_opacity: 0.99                           # merged opacity is clamped to this, (0, 1)
    seed: 11                                    # random choices (deterministic)
  masking:
    enabled: true                               # false: no mask at all (every pixel static, semantic prior ignored)
    semantic: "recording"                       # M_sem: none, recording, bus, onnx:PATH or hog
    onnx_threshold: 0.5                         # model output above this = dynamic, (0, 1)
    dilation_px: 4                              # Eq. 2: square kernel of radius this, processing px (0 = off)
    tau_map: 0.2                                # Eq. 7/13 visibility: render opacity above this, [0, 1)
    tau_geo_m: 0.15                             # Eq. 5 depth consistency threshold, metres (> 0)
    tau_break: 0.5                              # Eq. 7 circuit breaker: geometric mask off above this dynamic fraction, (0, 1]
    geometric: true                             # Eq. 3-5 geometric mask over the keyframe window
    visibility: true                            # M_vis in the mapping and backtracking masks
    decoupled: true                             # false: every stage takes the tracking mask (ablation)
    backtrack_keyframes: 4                      # |K_rand|, historical keyframes per mapping step (0 = off)
    backtrack_weight: 1.0                       # lambda_back (Eq. 15), >= 0
    history_size: 32                            # keyframes kept beyond the window (uniform sample), >= 0
    backtrack_pixel_stride: 2                   # history views render every n-th pixel in x and y (>= 1)
  raster:
    near_m: 0.01                                # Gaussians with camera z below this are culled, metres
    low_pass_px2: 0.3                           # EWA low-pass: added to the 2D covariance diagonal, px^2
    alpha_min: 0.003921569                      # contributions with smaller alpha are skipped
    alpha_max: 0.99                             # alpha is clamped to at most this
    transmittance_min: 1.0e-4                   # stop compositing a pixel below this transmittance
    kernel: auto                                # pixel loops: auto (avx2 where the CPU has it), portable or avx2
    blend: composite                            # Gaussians on a pixel: composite (3DGS alpha compositing in depth order) or surface (each pixel's front surface, order-independent)
  tracking_threads: 1                           # threads the service gives the tracking side (>= 1)
  mapping_threads: 1                            # threads the service gives the mapping side (>= 1)

bus:
  dds:
    enabled: true                               # publish on Cyclone DDS (CYCLONEDDS_URI selects the network)
    required: false                             # false: if DDS cannot start, log it and run without; true: exit
    domain_id: 0                                # DDS domain (ROS_DOMAIN_ID)
    pose_topic: "rt/splatmap/pose"              # PoseStamped topic ("" = off)
    tf_topic: "rt/tf"                           # TFMessage topic ("" = off)
    map_points_topic: "rt/splatmap/map_points"  # PointCloud2 topic ("" = off)
    status_topic: "splatmap/status"             # status topic ("" = off)
    snapshot_topic: "splatmap/map_snapshot"     # snapshot topic ("" = off)
    map_frame: "map"                            # frame id of poses and maps
    camera_frame: "camera"                      # child frame id of the tf
    pose_reliable: true                         # RELIABLE pose writer (matches reliable and best-effort readers)
    pose_history: 10                            # KEEP_LAST depth of the pose writer (>= 1)
    snapshot_chunk_gaussians: 16384             # Gaussians per snapshot chunk (>= 1)
    mask_topic: "rt/splatmap/dynamic_mask"      # Image masks read for semantic bus
    mask_queue: 16                              # masks kept for matching to frames (>= 1)
    mask_max_dt_ms: 5.0                         # mask-to-frame stamp tolerance, ms, (0, 1000]
    mask_wait_ms: 50.0                          # longest wait of tracking for a mask, ms, [0, 10000]
  lcm:
    enabled: true                               # publish on LCM
    required: false                             # false: if LCM cannot start, log it and run without; true: exit
    url: "udpm://239.255.76.67:7667?ttl=0"      # provider URL; the default is LCM's group with ttl=0 (this host only). Tests use memq:// or file://PATH?mode=w, never udpm
    pose_channel: "SPLATMAP_POSE"               # pose channel ("" = off)
    status_channel: "SPLATMAP_STATUS"           # status channel ("" = off)
    map_channel: "SPLATMAP_MAP"                 # map chunk channel ("" = off)
    map_chunk_gaussians: 4096                   # Gaussians per map chunk (>= 1)

snapshots:
  state_dir: "/var/lib/splatmapd"               # snapshots go to <state_dir>/snapshots
  period_s: 60.0                                # seconds between periodic snapshots; <= 0 = only on shutdown
  keep: 3                                       # snapshots kept on disk (>= 1)
  on_shutdown: true                             # write one when the daemon stops

publish:
  pose_queue: 64                                # poses waiting for the publisher (>= 1); oldest dropped
  map_period_s: 5.0                             # seconds between map publications (> 0)
  stall_timeout_s: 10.0                         # watchdog not fed after this long without a frame (> 0)

logging:
  level: "info"                                 # trace, debug, info, warn, error
  sink: "auto"                                  # auto (journald under systemd, else console), console, journald
  status_period_s: 10.0                         # seconds between status lines and status messages (> 0)
