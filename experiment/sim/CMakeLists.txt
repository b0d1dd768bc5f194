# The simulated participant (digital twin): body model, user controller, offline trial runner.
# Pure: Eigen, the control core, the simulated E-TWO, the task logic and the analysis (the trial
# summary's precision is the analysis'); no DDS.
add_library(ceac_sim STATIC body.cpp participant.cpp offline.cpp live.cpp arms.cpp study.cpp
                            population.cpp tune.cpp)
ceac_target_headers(ceac_sim sim ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_sim PUBLIC ceac_analysis ceac_contracts ceac_control ceac_kinematics ceac_hw_elbow ceac_tasks ceac_util
                                      Eigen3::Eigen nlohmann_json::nlohmann_json)
# The twin's validation against the paper's Results: reads sessions as `ceac report` does.
# The fit of the population's parameters on the table's fitted rows (ceac simulate fit).
add_library(ceac_sim_validation STATIC validation.cpp fit.cpp)
target_link_libraries(ceac_sim_validation PUBLIC ceac_sim ceac_report ceac_analysis)
