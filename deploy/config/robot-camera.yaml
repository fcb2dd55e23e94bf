# splatmapd example: a robot with an RGB-D camera, started by systemd (splatmapd.service), on the
# robot's DDS network (CYCLONEDDS_URI in /etc/splatmapd/splatmapd.env; robot-lan.xml is an
# example), snapshots in the unit's StateDirectory, /var/lib/splatmapd (snapshots.state_dir's
# default). Copy to /etc/splatmapd/splatmapd.yaml.
# Lists only what it changes; every other key keeps its default (splatmapd.yaml lists them all).

source:
  # Live camera (V4L2, e.g. a RealSense over UVC): `spec: v4l2:/dev/video0` once the camera
  # drivers land (issue 6); until then a spec the daemon does not know is rejected as a config
  # error (exit 78), so this example replays an LCM log instead (--source overrides it).
  spec: lcmlog:/var/lib/splatmapd/camera.lcmlog
on_source_end: idle                  # a camera does not end; if it stops, keep serving the map
snapshots:
  keep: 5                            # keep the last 5 snapshots on disk
bus:
  dds:
    required: true                   # the robot needs DDS: exit (systemd restarts) if it fails
  lcm:
    enabled: false                   # this robot uses DDS only
