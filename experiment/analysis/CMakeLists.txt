# The paper's metrics and statistics (`ceac analyze`, `ceac stats`): pure C++, no DDS.
find_package(Boost REQUIRED)
add_library(ceac_analysis STATIC filter.cpp sparc.cpp trial.cpp metrics.cpp stats.cpp)
ceac_target_headers(ceac_analysis analysis ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_analysis PUBLIC ceac_util Boost::boost)
