# ceac-mocap: motion capture -> ceac/mocap/frame (docs/tasks.md, "ceac-mocap"). Command-line flags
# override these keys. Relative paths are relative to this file.
source_id: optitrack          # MocapFrame.source_id (DDS key); a CSV replay defaults to "replay"
source: natnet                # natnet (OptiTrack Motive stream) | csv (a recording)
natnet:
  bind: 127.0.0.1             # local address; in the lab 0.0.0.0 (unicast from the Motive PC) or
                              # the multicast group address itself (multicast)
  port: 1511                  # Motive's data port (multicast, or listening only)
  multicast_group: ""         # "" = unicast; Motive's default multicast group is 239.255.42.99
  multicast_interface: 0.0.0.0  # local interface (address) that joins the group
  server_address: ""          # the Motive PC: NAT_CONNECT handshake on its command port (unicast
                              # needs it; "" = only listen on `port`, multicast only)
  command_port: 1510          # Motive's command port
  keepalive_period_s: 1.0     # unicast: NAT_KEEPALIVE period (Motive stops streaming without)
  version: auto               # NatNet bitstream: auto (the server's reply; else from the layout)
                              # or 3.0, 3.1, 4.0, 4.1, 4.2, 4.3 (Motive 3.x default: 4.x)
  pen_rigid_body_id: 1        # Motive's streaming id of the pen rigid body
  # pen_rigid_body_name: Pen  # or its name in Motive (needs server_address; the id is ignored)
  pen_tip_offset_m: [0.0, 0.0, 0.0]  # pen tip in the pen rigid body's frame (m)
csv:
  path: ""                    # recording: t_s,pen_x,pen_y,pen_z[,pen_valid,trunk_deg,shoulder_deg,elbow_deg]
  speed: 1.0                  # replay speed factor (2 = twice as fast; <= 0 = as fast as possible)
  loop: false                 # start over at the end (otherwise exit 0 at the end)
  wait_for_reader_s: 5.0      # wait up to this long for a subscriber before replaying
transform:                    # fixed rigid transform mocap frame -> task (screen) frame; give at
                              # most one form (none = identity). Do not ALSO set ceac-task's
                              # calibration.points_file, or the transform is applied twice.
  translation_m: [0.0, 0.0, 0.0]        # task-frame position of the mocap origin (m)
  rotation_wxyz: [1.0, 0.0, 0.0, 0.0]   # rotation mocap -> task as a unit quaternion w, x, y, z
  # matrix: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]  # or a row-major rigid 4x4 (no scale)
  # calibration_points_file: calibration.csv      # or fit it: screen_x,screen_y,mocap_x,mocap_y,mocap_z
heartbeat_period_s: 0.5       # heartbeat on ceac/health/heartbeat (counters: see docs/tasks.md)
log_level: info               # trace | debug | info | warn | error
