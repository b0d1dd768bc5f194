# A short simulated session for `make demo` (docs/protocol.md): per arm, 2 drawing trials on the
# small path at FAST and 1 recorded reaching round; no training, no reaching practice.
name: demo
description: Demo session - 2 small FAST drawing trials and 1 reaching round per arm condition.
arms:
  order: alternate
  first: [natural, prosthesis]
controller:
  prosthesis: {mode: ceac, deadzone_deg: 2.0, cutoff_hz: 0.1, gain_per_s: 3.0}
  natural: {mode: locked}
drawing:
  sizes:
    - {size: small, path: experiment/paths/experimental_small.csv}
  speeds: [FAST]
  repetitions: 2
  zone_feedback: true
reaching:
  recorded: {layout: experiment/layouts/reaching_main.csv, rounds: 1}
trial_timeout_s: 120
