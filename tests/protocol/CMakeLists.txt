# Protocol sessions: the protocol library (pure) and `ceac session` against the real ceac-task.
ceac_add_unit_test(test_protocol SOURCES test_protocol.cpp LIBS ceac_protocol ceac_test_support)
add_dependencies(test_protocol ceac)  # AFinishedSessionResumesToAllDoneWithoutPeers
ceac_add_dds_test(test_session_run DOMAIN 70 TIMEOUT 150 SOURCES test_session_run.cpp
                  LIBS ceac_dds ceac_tasks ceac_test_support nlohmann_json::nlohmann_json)
add_dependencies(test_session_run ceac ceac-task)
ceac_add_dds_test(test_session_keys DOMAIN 71 TIMEOUT 120 SOURCES test_session_keys.cpp
                  LIBS ceac_dds ceac_tasks ceac_test_support nlohmann_json::nlohmann_json)
add_dependencies(test_session_keys ceac ceac-task)
ceac_add_dds_test(test_session_logger DOMAIN 72 TIMEOUT 150 SOURCES test_session_logger.cpp
                  LIBS ceac_dds ceac_tasks ceac_recording ceac_test_support
                       nlohmann_json::nlohmann_json)
add_dependencies(test_session_logger ceac ceac-task ceac-logger)
ceac_add_unit_test(test_session_runner SOURCES test_session_runner.cpp
                   LIBS ceac_protocol ceac_test_support)
# Issue 20: the NASA-TLX questionnaire (scripted input).
ceac_add_unit_test(test_tlx SOURCES test_tlx.cpp LIBS ceac_protocol ceac_test_support)
ceac_add_dds_test(test_session_tlx DOMAIN 200 TIMEOUT 150 SOURCES test_session_tlx.cpp
                  LIBS ceac_dds ceac_tasks ceac_test_support nlohmann_json::nlohmann_json)
add_dependencies(test_session_tlx ceac ceac-task ceac-logger)
