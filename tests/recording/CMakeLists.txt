# The recording: store, recorder and export (unit), the real ceac-logger (record, kill -9, full
# disk, unwritable directory) and ceac play. DDS domains 50..59.
ceac_add_unit_test(test_recording_store SOURCES test_recording_store.cpp
                   LIBS ceac_recording_export ceac_contracts nlohmann_json::nlohmann_json ceac_test_support)
add_dependencies(test_recording_store ceac)
ceac_add_unit_test(test_export_clocks SOURCES test_export_clocks.cpp
                   LIBS ceac_recording_export ceac_contracts nlohmann_json::nlohmann_json ceac_test_support)
ceac_add_dds_test(test_logger_record DOMAIN 50 SOURCES test_logger_record.cpp
                  LIBS ceac_recording ceac_recording_codec ceac_contracts ceac_dds ceac_util ceac_test_support)
ceac_add_dds_test(test_logger_crash DOMAIN 51 SOURCES test_logger_crash.cpp
                  LIBS ceac_recording ceac_recording_codec ceac_contracts ceac_dds ceac_util ceac_test_support)
ceac_add_dds_test(test_play DOMAIN 52 SOURCES test_play.cpp
                  LIBS ceac_recording ceac_recording_codec ceac_contracts ceac_dds ceac_util ceac_test_support)
add_dependencies(test_logger_record ceac ceac-logger)
add_dependencies(test_logger_crash ceac-logger)
add_dependencies(test_play ceac)
# The logger's raw capture (dds::TopicCapture) against typed writers: domain 130 (130..139).
ceac_add_dds_test(test_raw_capture DOMAIN 130 SOURCES test_raw_capture.cpp
                  LIBS ceac_recording ceac_recording_codec ceac_contracts ceac_dds ceac_util
                       ceac_test_support)
# Self-describing recordings: the stored IDL and `ceac dump` (unit, no DDS).
ceac_add_unit_test(test_dump SOURCES test_dump.cpp
                   LIBS ceac_recording_dump ceac_contracts nlohmann_json::nlohmann_json ceac_test_support)
add_dependencies(test_dump ceac)
# Session integrity and true metadata of `ceac export` (unit, no DDS).
ceac_add_unit_test(test_export_integrity SOURCES test_export_integrity.cpp
                   LIBS ceac_recording_export ceac_contracts nlohmann_json::nlohmann_json ceac_test_support)
# Issue 20: the session's NASA-TLX exported as tlx.csv (unit, no DDS).
ceac_add_unit_test(test_export_tlx SOURCES test_export_tlx.cpp
                   LIBS ceac_recording_export ceac_contracts nlohmann_json::nlohmann_json
                        ceac_test_support)
# Gap records (issue 17): the detector on a fake clock, table `gaps`, logger restarts (unit).
ceac_add_unit_test(test_gaps SOURCES test_gaps.cpp LIBS ceac_recording ceac_test_support)
# The real ceac-logger writes gap records (issue 17): DDS domain 220 (220..229).
ceac_add_dds_test(test_logger_gaps DOMAIN 220 SOURCES test_logger_gaps.cpp
                  LIBS ceac_recording ceac_recording_codec ceac_dds ceac_util ceac_test_support)
add_dependencies(test_logger_gaps ceac-logger)
# ceac play and the control path: not played by default, refused with a live controller that is
# not simulated, played into `ceac-controller --sim` (helper A's domains 225..228).
ceac_add_dds_test(test_play_control DOMAIN 225 SOURCES test_play_control.cpp
                  LIBS ceac_recording ceac_recording_codec ceac_contracts ceac_dds ceac_util ceac_test_support)
add_dependencies(test_play_control ceac ceac-controller)
