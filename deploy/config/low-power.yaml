# splatmapd profile: one CPU core at 30 Hz input (a Raspberry Pi class board, or a robot computer
# where one core is all the mapper may take). Pin the daemon with `taskset -c 0` or systemd's
# CPUAffinity=, and combine with a source: e.g. splatmapd --config low-power.yaml --source ...
# Lists only what it changes from the defaults (splatmapd.yaml lists them all). Measured with
# tests/bench/bench_low_power.py (README, "One-core profile").

runner:
  frame_queue: 1                     # a frame waits for tracking at most one frame period
pipeline:
  processing:
    width: 240                       # 240x180: about half the pixels of the default 320x240
  tracking:
    budget_ms: 25.0                  # leaves part of each 33 ms frame period to mapping
    coarse:
      max_iterations_per_level: 6    # Gauss-Newton iterations per pyramid level
  keyframes:
    max_interval: 8                  # fewer keyframes: the mapper shares the core
  mapping:
    window_size: 6                   # keyframes optimised together
    max_iterations: 15
    budget_ms: 150.0                 # per keyframe
  map_budget:
    max_gaussians: 60000             # a 240-px map needs fewer Gaussians for the same coverage
  masking:
    backtrack_keyframes: 2           # historical keyframes per mapping step
    history_size: 16
  tracking_threads: 1
  mapping_threads: 1
