ceac_add_idl_library(ceac_msgs IDL
  Health.idl
  Tracker.idl
  Elbow.idl
  Controller.idl
  Mocap.idl
  Task.idl
  Session.idl
  Clock.idl)
