# ceac-task: the drawing / reaching task server. Relative paths are relative to this file.
paths_dir: ../experiment/paths        # path files (load "name" -> <paths_dir>/name.csv)
layouts_dir: ../experiment/layouts    # reaching layouts
drawing:
  zone_half_width_m: 0.01             # tolerance zone each side of the path (paper: 1 cm)
  pen_down_m: 0.002                   # trace drawn within 2 mm of the surface
  feedback_requires_pen_down: true    # green only while the pen is also down
  start_threshold_m: 0.003            # displacement beyond the start line that starts a trial
  start_radius_m: 0.05                # ... counted only this close to the start point
  end_radius_m: 0.01                  # return: within this of the end point (paper: 1 cm)
  immobile_radius_m: 0.003            # immobility: pen stays within this radius
  immobile_s: 0.5                     # ... for this long
  min_coverage: 0.8                   # fraction of the path passed before a return counts
  edge_hysteresis_m: 0.001            # feedback: green from zone - 0.5 mm, white beyond zone + 0.5 mm
  min_switch_interval_s: 0.35         # feedback: colour changes >= 0.35 s apart (<= 3 a second)
reaching:
  sphere_radius_m: 0.01               # tolerance sphere on the target top (paper: 1 cm)
  dwell_s: 2.0                        # countdown (paper: 2 s)
display:
  width_px: 1920                      # the lab's 42-inch screen
  height_px: 1080
  px_per_m: 2064                      # 1920 px over 0.930 m
  show_status: false                  # operator line (trial, phase, timer) on the participant's screen
  fullscreen: true
  vsync: true                         # SDL2 window presents at the display's refresh
  monitor: 0                          # SDL display index of the participant's screen
  text_mm: 7                          # label / instruction cap height on the screen (mm)
  title_mm: 12                        # speed instruction / reaching header cap height (mm)
output:
  dir: ""                             # the record (both modes); or --output DIR; "" = none
  video: true                         # constant-rate MJPG .avi + .frames.csv per trial
  snapshots: true                     # PNG at each event
  video_fps: 60                       # the video's constant rate (the display's refresh)
  video_scale: 0.5                    # video size / screen size (1080p MJPG cannot keep up at 60 Hz)
mocap:
  source_id: ""                       # accept frames from any source ("optitrack", "sim", ...)
  stale_s: 0.5                        # DEGRADED heartbeat if frames stop during a trial
calibration:
  points_file: ""                     # CSV screen_x,screen_y,mocap_x,mocap_y,mocap_z; "" = none
  max_rms_m: 0.003
  min_points: 4
  min_spread_m: 0.05
heartbeat_period_s: 0.5
log_level: info
