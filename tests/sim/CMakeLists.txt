# The simulated participant (issue 4). tinyxml2 (a Fast DDS dependency): the figures' SVG checks.
find_package(tinyxml2 CONFIG REQUIRED)
ceac_add_unit_test(test_sim SOURCES test_sim.cpp LIBS ceac_sim ceac_analysis ceac_test_support)
ceac_add_unit_test(test_simulate_cli SOURCES test_simulate_cli.cpp
                   LIBS ceac_sim ceac_test_support nlohmann_json::nlohmann_json
                   tinyxml2::tinyxml2)
add_dependencies(test_simulate_cli ceac)
# Issue 20: the optimised simulation gives the same bits as before.
ceac_add_unit_test(test_sim_golden SOURCES test_sim_golden.cpp LIBS ceac_sim ceac_test_support)
target_include_directories(test_sim_golden PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
ceac_add_unit_test(test_twin_cli SOURCES test_twin_cli.cpp
                   LIBS ceac_report ceac_util ceac_test_support nlohmann_json::nlohmann_json)
add_dependencies(test_twin_cli ceac)
# Issue 20: the population fit (Nelder-Mead and the parameter search) on synthetic problems.
ceac_add_unit_test(test_sim_fit SOURCES test_sim_fit.cpp LIBS ceac_sim_validation)
# `ceac whatif` on a recorded input dropout (in-process, no DDS).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
ceac_add_unit_test(test_whatif SOURCES test_whatif.cpp
                   LIBS ceac_whatif ceac_report ceac_util opencv_core opencv_imgcodecs)
target_include_directories(test_whatif PRIVATE ${OpenCV_INCLUDE_DIRS})
