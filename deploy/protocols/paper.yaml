# The paper's protocol (docs/protocol.md). Paths are relative to the repository root.
name: paper
description: >-
  CEAC drawing and reaching study: training, drawing (large then small path at SLOW, MEDIUM,
  FAST, 4 repetitions each = 24 trials), reaching (2 practice rounds on the alternative layout,
  3 recorded rounds), under the natural arm (wrist orthosis, elbow locked) and the prosthesis.
arms:
  order: alternate                  # odd participant numbers: natural first; even: prosthesis first
  first: [natural, prosthesis]
controller:
  prosthesis: {mode: ceac, deadzone_deg: 2.0, cutoff_hz: 0.1, gain_per_s: 3.0}
  natural: {mode: locked}           # the prosthesis elbow does not move in the natural condition
training:                           # timed free practice with zone feedback, before each arm's blocks
  arms: [natural, prosthesis]
  speed: MEDIUM
  zone_feedback: true
  drawing:                          # 5 x 150 s = 12.5 min (paper: 10-15 min)
    - {path: experiment/paths/square.csv, duration_s: 150}
    - {path: experiment/paths/circle.csv, duration_s: 150}
    - {path: experiment/paths/ellipse.csv, duration_s: 150}
    - {path: experiment/paths/racetrack_a.csv, duration_s: 150}
    - {path: experiment/paths/racetrack_b.csv, duration_s: 150}
  reaching:                         # 5 min (paper)
    - {layout: experiment/layouts/reaching_practice.csv, duration_s: 300}
drawing:
  sizes:
    - {size: large, path: experiment/paths/experimental_large.csv}
    - {size: small, path: experiment/paths/experimental_small.csv}
  speeds: [SLOW, MEDIUM, FAST]
  repetitions: 4
  zone_feedback: true
reaching:
  practice: {layout: experiment/layouts/reaching_practice.csv, rounds: 2}
  recorded: {layout: experiment/layouts/reaching_main.csv, rounds: 3}
trial_timeout_s: 180
