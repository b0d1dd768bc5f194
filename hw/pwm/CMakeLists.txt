# H-bridge backend of the elbow interface: sysfs hardware PWM + a libgpiod direction pin.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
add_library(ceac_hw_pwm STATIC sysfs_io.cpp sysfs_pwm.cpp direction_pin.cpp pwm_elbow.cpp)
target_include_directories(ceac_hw_pwm PUBLIC ${CMAKE_SOURCE_DIR}/hw)
target_link_libraries(ceac_hw_pwm PUBLIC ceac_util PRIVATE PkgConfig::LIBGPIOD)
