# splatmapd example: a robot with an RGB-D camera, started by systemd (splatmapd.service), on the
# robot's DDS network (CYCLONEDDS_URI in /etc/splatmapd/splatmapd.env; robot-lan.xml is an
# example), snapshots in the unit's StateDirectory, /var/lib/splatmapd (snapshots.state_dir's
# default). Copy to /etc/splatmapd/splatmapd.yaml.
# Lists only what it changes; every other key keeps its default (splatmapd.yaml lists them all).

source:
  # Live camera: a RealSense D4xx over V4L2 (colour node, Z16 depth node; `v4l2-ctl
  # --list-devices` shows them). README "Cameras" has the intrinsics/extrinsics keys for
  # unregistered depth; --source overrides this key.
  spec: v4l2:/dev/video4,/dev/video0
  camera:
    on_absent: retry                 # at boot the camera may appear after the daemon starts
on_source_end: idle                  # a camera does not end; if it stops, keep serving the map
snapshots:
  keep: 5                            # keep the last 5 snapshots on disk
bus:
  dds:
    required: true                   # the robot needs DDS: exit (systemd restarts) if it fails
  lcm:
    enabled: false                   # this robot uses DDS only
