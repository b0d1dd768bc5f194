# `ceac report`: metrics of exported sessions, statistics, PLplot figures, one HTML page.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOTCXX REQUIRED IMPORTED_TARGET plplot-c++)
add_library(ceac_report STATIC report.cpp plots.cpp)
target_include_directories(ceac_report PUBLIC ${CMAKE_SOURCE_DIR}/experiment)
target_link_libraries(ceac_report PUBLIC ceac_analysis PRIVATE PkgConfig::PLPLOTCXX)
