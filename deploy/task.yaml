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
reaching:
  sphere_radius_m: 0.01               # tolerance sphere on the target top (paper: 1 cm)
  dwell_s: 2.0                        # countdown (paper: 2 s)
display:
  width_px: 1920                      # the lab's 42-inch screen
  height_px: 1080
  px_per_m: 2064                      # 1920 px over 0.930 m
  show_status: true
  fullscreen: true
output:
  dir: ""                             # headless output; or --output DIR
  video: true                         # MJPG .avi per trial
  snapshots: true                     # PNG at each event
  video_fps: 60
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
