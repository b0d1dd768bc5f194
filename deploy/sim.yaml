# The control loop on simulated hardware, on one machine: ceac launch deploy/sim.yaml
# (the whole simulated study, with the task server, the simulated participant and the logger,
# is deploy/sim_study.yaml).
description: tracker (simulated trunk) -> controller (simulated E-TWO), loopback only
env:
  CEAC_DDS_PROFILES: deploy/profiles/sim.xml
  CEAC_DDS_PROFILE: ceac_sim
stop_timeout_s: 5
processes:
  - name: controller
    command: [ceac-controller, --config, deploy/controller.yaml, --sim]
  - name: tracker
    command: [ceac-tracker, --config, deploy/tracker.yaml, --sim, --profile, sine]
  # This host's reference clock, so that `ceac monitor` shows measured offsets (~0 here).
  - name: clock
    command: [ceac-clock, --reference]
