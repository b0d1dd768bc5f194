# The whole simulated study on one machine (docs/demo.md, docs/deployment.md): the control loop
# on simulated hardware, the task server without a screen, the simulated participant and the
# logger. Then run the session against it:
#   build/bin/ceac launch deploy/sim_study.yaml --domain 90 &
#   build/bin/ceac session --protocol deploy/protocols/demo.yaml --participant demo01 \
#       --stature 1.80 --sim --sessions runs/demo/sessions --domain 90
# DDS: the built-in loopback set-up (UDPv4 on 127.0.0.1 only, docs/deployment.md), no profile file:
# deploy/profiles/sim.xml names data_reader profiles after the topics (KEEP_LAST 1), which would
# override the logger's KEEP_ALL readers. Relative paths are relative to the repository root
# (run from there, as `make demo` does).
description: the simulated study - tracker, controller, task server, simulated participant, logger
stop_timeout_s: 5
processes:
  # The logger first, so that it has matched every writer before the session starts.
  - name: logger
    command: [ceac-logger, --session-dir, runs/demo/sessions/demo01-demo]
  - name: tracker
    # The simulated participant stands upright at the start: calibrate on its first pose.
    command: [ceac-tracker, --config, deploy/tracker.yaml, --source, udp, --port, "5005",
              --calibration-file, none, --calibrate-on-first-pose]
  # Its simulated E-TWO; ceac session sets the law per arm condition (locked with the natural arm).
  - name: controller
    command: [ceac-controller, --config, deploy/controller.yaml, --sim]
  # Without --config: deploy/task.yaml's task settings at 1280 x 720 (cheaper headless video).
  - name: task
    command: [ceac-task, --headless, --output, runs/demo/task]
  # Switches its arm per trial from the session's trial_start events; --arm until the first one.
  - name: sim
    command: [ceac-sim, --config, services/sim/sim.yaml, --arm, natural, --tracker-port, "5005",
              --stature, "1.80"]
    start_delay_s: 0.5
