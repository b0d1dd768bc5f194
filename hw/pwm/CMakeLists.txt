# H-bridge backend of the elbow interface: sysfs hardware PWM + a libgpiod direction pin.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
add_library(ceac_hw_pwm STATIC sysfs_io.cpp sysfs_pwm.cpp direction_pin.cpp pwm_elbow.cpp)
ceac_target_headers(ceac_hw_pwm pwm ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_hw_pwm PUBLIC ceac_hw_elbow ceac_util PRIVATE PkgConfig::LIBGPIOD)
