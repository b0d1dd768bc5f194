# Hardware interfaces and their simulated backends (added by the control-loop work).
add_subdirectory(elbow)
add_subdirectory(roboclaw)
add_subdirectory(pwm)
add_subdirectory(tracker)
add_subdirectory(mocap)
