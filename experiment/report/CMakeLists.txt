# `ceac report`: metrics of exported sessions, statistics, PLplot figures, one HTML page.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOTCXX REQUIRED IMPORTED_TARGET plplot-c++)
# The C library too: Fig. 8 reads the 3-D projection from the stream (plgpls, plstrm.h).
pkg_check_modules(PLPLOTC REQUIRED IMPORTED_TARGET plplot)
add_library(ceac_report STATIC report.cpp plots.cpp paper_figures.cpp workload.cpp)
ceac_target_headers(ceac_report report ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_report PUBLIC ceac_analysis nlohmann_json::nlohmann_json
                                  PRIVATE PkgConfig::PLPLOTCXX PkgConfig::PLPLOTC)
