# ceac-tracker configuration (docs/deployment.md). Command-line flags override these keys.
source_id: vive-back          # key of the published samples
source: udp                   # udp | csv | sim
udp:
  bind: 127.0.0.1             # 0.0.0.0 on the Pi to hear the lab's tracker PC
  port: 5005
  allowed_senders: [127.0.0.0/8]  # on the Pi: the tracker PC's address, e.g. [192.168.10.2]
  max_rows_per_datagram: 64   # a datagram with more rows is refused whole
  max_rows_per_poll: 256      # rows handled between publishing and reporting
  sender_release_s: 1.0       # one sender is followed; another only after it is silent this long
calibration:                  # docs/tracker-udp.md, "Calibration"
  # file: /var/lib/ceac/tracker-vive-back.calibration   # default: <state dir>/tracker-<id>.calibration
  # on_missing: wait          # default: wait for udp (valid = false until `ceac calibrate`),
  #                           # first_pose for csv and sim
csv:
  path: deploy/data/trunk_demo.csv
  speed: 1.0                  # timing factor (<= 0: as fast as possible)
  loop: false                 # replay forever; needs speed > 0 and rows spanning some time
sim:
  profile: still              # still | step | ramp | sine
  rate_hz: 90
  sway_deg: 0.8
  sway_hz: 0.25
  start_s: 2.0
  amplitude_deg: 10.0
  ramp_deg_s: 5.0
  period_s: 8.0
  noise_deg: 0.05
axes:                         # tracking universe (OpenVR standing universe)
  up: [0, 1, 0]
  forward: [0, 0, -1]         # or auto: the participant's heading at calibration, from the
                              # tracker's own tracker_forward axis (docs/control.md, trunk angle)
  # tracker_forward: [0, 0, -1]  # with auto: tracker-frame axis pointing the way the wearer faces
validation:
  max_jump_m: 0.15            # SLAM relocalisation guard
  max_jump_deg: 30.0
  max_rate_deg_s: 360.0       # a turn faster than this (+ 3 deg) between rows is a jump too; 0 = off
  quaternion_norm_tolerance: 0.05
  max_age_s: 0.05             # rows older than this (device time against arrival) are refused
  clock_drift_ppm: 500        # allowed drift between the tracker PC's clock and ours
  rebase_silence_s: 0.1       # a new time base only after the old one has been silent this long
