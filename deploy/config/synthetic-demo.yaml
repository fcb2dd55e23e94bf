# splatmapd example: the built-in synthetic scene (no camera, no files), paced like a live
# camera (30 Hz, about 10 s), then a final refinement of the map (at most 10 s), a final
# snapshot and exit.
#   splatmapd --config deploy/config/synthetic-demo.yaml
# Lists only what it changes, plus the two keys that make it a demo; every other key keeps its
# default (deploy/config/splatmapd.yaml lists them all with their meaning).

source:
  spec: synthetic                    # the built-in procedural room, 300 frames (the default)
on_source_end: exit                  # final snapshot, then exit 0 (the default)
snapshots:
  state_dir: /tmp/splatmapd-demo     # snapshots in /tmp/splatmapd-demo/snapshots, not /var/lib
  period_s: 5.0                      # a snapshot every 5 s besides the final one, seconds
bus:
  lcm:
    url: file:///tmp/splatmapd-demo.lcmlog?mode=w  # LCM into a log file instead of the network
logging:
  status_period_s: 2.0               # a status line every 2 s (the demo is short), seconds
