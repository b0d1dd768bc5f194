# The whole simulated study as real processes (docs/demo.md): a short session recorded by the
# logger and exported, with no sample lost. DDS domains 80..89.
ceac_add_dds_test(test_demo_session DOMAIN 80 TIMEOUT 300 SOURCES test_demo_session.cpp
                  LIBS ceac_recording ceac_recording_export ceac_contracts ceac_dds ceac_security ceac_util ceac_test_support
                       nlohmann_json::nlohmann_json)
add_dependencies(test_demo_session ceac ceac-logger ceac-sim ceac-tracker ceac-controller ceac-task)

# A trunk-input dropout mid-trial (ceac-tracker frozen) through the same rig: the controller
# stops the elbow, the export and `ceac whatif` show the dropout.
ceac_add_dds_test(test_dropout_session DOMAIN 81 TIMEOUT 300 SOURCES test_dropout_session.cpp
                  LIBS ceac_contracts ceac_dds ceac_util ceac_test_support)
add_dependencies(test_dropout_session ceac ceac-logger ceac-sim ceac-tracker ceac-controller ceac-task)
