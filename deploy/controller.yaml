# ceac-controller configuration (docs/deployment.md, docs/control.md, docs/hardware.md).
mode: ceac                    # ceac | ccc | locked
law:
  deadzone_deg: 2.0           # zeta
  cutoff_hz: 0.1              # f_c (tau = 1 / (2 pi f_c) = 1.59 s)
  gain_per_s: 3.0             # lambda
limits:                       # with elbow.<backend>.limits, the tighter of the two applies
  max_velocity_deg_s: 50.0    # E-TWO: ~50 deg/s flexing against gravity; above the backend's max: refused
  min_flexion_deg: 5.0        # soft ROM limits
  max_flexion_deg: 135.0
  braking_time_s: 0.25        # towards a limit, speed <= distance / this: the elbow never coasts past it
input:
  rate_hz: 90.0               # the tracker's pose rate (VIVE Ultimate via the lab reader: 90 Hz)
  deadline_periods: 5         # input older than this many periods stops the elbow (55.6 ms at 90 Hz)
  # deadline_s: 0.05          # or the deadline in seconds (instead of the two above)
  max_dt_s: 0.2               # a longer gap between samples is a dropout (re-seed)
  source_id: ""               # follow only this TrunkAngle source; "" = the first one heard
  release_s: 1.0              # a followed source silent for deadline_s + this is released (another may take over)
  max_abs_phi_deg: 120.0      # |phi| beyond this is refused as garbage (stop, re-seed)
  start_max_abs_phi_deg: 5.0  # the law starts only within this of the tracker's upright (0 = anywhere)
loop:
  period_s: 0.005             # the loop also runs on every sample
  watchdog_s: 0.1             # loop stalled longer than this: motor stopped, FAULT until it runs again
live:                         # bounds on live parameter requests (ceac/controller/parameters)
  max_deadzone_deg: 10.0
  max_gain_per_s: 10.0
  min_cutoff_hz: 0.01
  max_cutoff_hz: 1.0
realtime:                     # the control thread (Linux); refused at start-up if not permitted
  priority: 0                 # SCHED_FIFO priority 1..99; 0 = normal scheduling
  lock_memory: false          # mlockall: no page faults in the loop
elbow:
  backend: sim                # sim | roboclaw | pwm
  sim:
    initial_flexion_deg: 90.0
    position_noise_deg: 0.1
    motor_time_constant_s: 0.05
  # The ISIR Hosmer E-TWO on a RoboClaw (set backend: roboclaw). Numbers from isir/SAM
  # (src/components/internal/actuators/osmer_elbow.cpp, OsmerElbow); docs/hardware.md says where
  # each comes from and how to measure your own arm (`ceac elbow calibrate`).
  roboclaw:
    device: /dev/serial0        # SAM: /dev/ttyAMA0 (= serial0 with dtoverlay=disable-bt)
    baud: 230400                # SAM: B230400
    address: 0x80               # SAM: 0x80, motor M1
    counts_per_deg: 23422       # SAM: set_params_technical(23422, ...)
    encoder_sign: -1            # SAM's angle is 0 straight, flexion negative
    offset_counts: 0            # SAM homes: count = 2 x 23422 at its +2 deg end stop (flexion -2 deg)
    max_qpps: 1295000           # SAM: set_params_velocity(..., 1295000), 55.3 deg/s
    accel_deg_s2: 600.0         # SAM moves with 100 deg/s^2; 600 keeps the loop's stops short
    limits:                     # SAM: set_params_limits(-100, 0) = flexion 0..100 deg
      min_flexion_deg: 0.0
      max_flexion_deg: 100.0
    command_mode: position      # the drive ends every move at the ROM limit by itself
    drive_serial_timeout_s: 0.5 # the drive stops M1 if the Pi is silent this long (firmware 4.x)
    status_format: auto         # from the firmware version: v4 (4.x) or legacy (older)
