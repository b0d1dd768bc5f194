# ceac-sim: the simulated participant in real time (docs/simulation.md, "Real time over DDS").
# Every key is optional; shown with its default. Command-line options override them.
seed: 1                 # the participant (belief errors, motor noise, sway); --seed
stature_m: 1.80         # 1.70-1.96 m in the paper; --stature
arm: prosthesis         # natural | prosthesis; --arm
mode: ceac              # the law the user was trained with (its beliefs): ceac | ccc
law:                    # the law parameters the user believes (copy the controller's law.*)
  deadzone_deg: 2.0
  cutoff_hz: 0.1
  gain_per_s: 3.0
physics:
  rate_hz: 200          # model steps per second (dt = 5 ms, as offline)
  max_catch_up_s: 0.1   # further behind than this, steps are skipped (counted), not caught up
tracker:
  port: 5005            # UDP to 127.0.0.1:port (ceac-tracker --source udp --port P); --tracker-port
  rate_hz: 90           # VIVE rows per second
  noise_deg: 0.05       # orientation noise about the flexion axis (deg), as offline
mocap:
  rate_hz: 60           # MocapFrames per second on ceac/mocap/frame
  source_id: sim
elbow:
  stale_s: 0.2          # ElbowState older than this is not used (prosthesis: the elbow is held)
return_s: 1.5           # back to the rest posture after a trial (s)
# paths_dir / layouts_dir: where trial names resolve (default: the source tree's experiment/paths
# and experiment/layouts, as ceac-task); a path containing '/' or ending in .csv is a file.
heartbeat_period_s: 0.5
