# splatmapd example: replay a TUM RGB-D sequence as fast as it can be processed, every frame,
# then exit with the final map in the state directory.
#   splatmapd --config deploy/config/tum-replay.yaml --source tum:/path/to/rgbd_dataset_freiburg1_xyz
# Lists only what it changes, plus the key that makes it a replay; every other key keeps its
# default (deploy/config/splatmapd.yaml lists them all with their meaning).

source:
  spec: tum:/data/tum/rgbd_dataset_freiburg1_xyz  # the sequence folder; --source overrides it
  pacing:
    real_time: false                 # do not wait for the recorded timestamps: offline speed
runner:
  drop_frames: false                 # never drop a frame: tracking takes every one in turn
on_source_end: exit                  # final snapshot, then exit 0 (the default)
snapshots:
  state_dir: ./splatmapd-tum         # relative to the working directory
  period_s: 0.0                      # no periodic snapshots: only the final one
bus:
  lcm:
    url: file://./splatmapd-tum.lcmlog?mode=w  # record what was published, for offline analysis
