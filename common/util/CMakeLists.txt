# Clocks, logging, YAML config helpers, CSV reading with file:line:column errors.
add_library(ceac_util STATIC logging.cpp config.cpp csv.cpp errno_text.cpp process_group.cpp
                             systemd_notify.cpp)
ceac_target_headers(ceac_util util ${CMAKE_CURRENT_SOURCE_DIR})
# CLI11 for cli_checks.hpp (header-only).
target_link_libraries(ceac_util PUBLIC spdlog::spdlog yaml-cpp Threads::Threads CLI11::CLI11)
# sd_notify (Type=notify, the watchdog keep-alive) where libsystemd is there (Debian:
# libsystemd-dev); without it the notifier is a no-op.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(SYSTEMD QUIET IMPORTED_TARGET libsystemd)
endif()
if(SYSTEMD_FOUND)
  target_link_libraries(ceac_util PRIVATE PkgConfig::SYSTEMD)
  target_compile_definitions(ceac_util PRIVATE CEAC_HAVE_SYSTEMD)
endif()
