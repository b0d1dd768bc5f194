include(GoogleTest)

# Unit tests of pure libraries: each test case its own ctest entry, run in parallel.
# Cross-built (make pi-arm64), the tests run under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR,
# cmake/aarch64-linux-gnu.cmake). Two kinds cannot, and carry the label `native-only`
# (`ctest -LE native-only` runs the rest): the DDS tests, because qemu 7.2 lacks
# setsockopt(IP_MULTICAST_IF), which Fast DDS 2.9's UDPv4 transport sets on every send socket
# whatever the profile (no sample leaves the process), and the tests that start other arm64
# executables (NATIVE_ONLY below: qemu-user does not follow execve, and this host has no
# binfmt_misc to do it).
set(CEAC_NATIVE_ONLY_LABEL "")
# tests/ helpers (support.hpp, status_testing.hpp): every test executable links them.
add_library(ceac_test_support INTERFACE)
target_include_directories(ceac_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
if(CMAKE_CROSSCOMPILING)
  set(CEAC_NATIVE_ONLY_LABEL native-only)
endif()

# GATE: the test is in the set CI runs under the sanitizers (label `gate`; the `gate_tests`
# target builds them all; docs/quality.md): unit tests of the libraries and the DDS suites, which
# fit CI's time budget where every process-level test would not. `unit_gate_tests` is its unit
# tests alone (no DDS): what CI cross-builds for arm64 and runs under qemu.
add_custom_target(gate_tests)
add_custom_target(unit_gate_tests)
function(ceac_gate_test name)
  add_dependencies(gate_tests ${name})
endfunction()

function(ceac_add_unit_test name)
  cmake_parse_arguments(ARG "NATIVE_ONLY;GATE" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} ceac_test_support GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE CEAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             CEAC_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  set(labels "")
  if(ARG_NATIVE_ONLY AND CEAC_NATIVE_ONLY_LABEL)
    list(APPEND labels ${CEAC_NATIVE_ONLY_LABEL})
  endif()
  if(ARG_GATE)
    list(APPEND labels gate)
    ceac_gate_test(${name})
    add_dependencies(unit_gate_tests ${name})
  endif()
  if(labels)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "${labels}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
  endif()
endfunction()

# DDS / process tests: one ctest entry per executable with its own DDS domain, so that ctest -j
# never puts two of them on the same domain. Give each a DOMAIN unique in this file.
# Under AddressSanitizer, processes with DDS participants run without its new/delete size check:
# Debian's Fast DDS 2.9 (built with statistics) allocates a StatisticsWriterImpl (88 bytes) and
# deletes it as an RTPSWriter (56 bytes) inside libfastrtps, on every DataWriter deletion. The
# unit tests keep the check. The rest of ASAN_OPTIONS is the Makefile's SAN_ENV.
set(CEAC_DDS_TEST_ENV "")
if(CEAC_SANITIZE MATCHES "address")
  set(CEAC_DDS_TEST_ENV "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:new_delete_type_mismatch=0")
endif()

function(ceac_add_dds_test name)
  cmake_parse_arguments(ARG "GATE" "DOMAIN;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} ceac_test_support GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE CEAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             CEAC_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set(env "CEAC_TEST_DOMAIN=${ARG_DOMAIN}")
  if(CEAC_DDS_TEST_ENV)
    list(APPEND env "${CEAC_DDS_TEST_ENV}")
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}" TIMEOUT ${ARG_TIMEOUT})
  set(labels "")
  if(CEAC_NATIVE_ONLY_LABEL)
    list(APPEND labels ${CEAC_NATIVE_ONLY_LABEL})
  endif()
  if(ARG_GATE)
    list(APPEND labels gate)
    ceac_gate_test(${name})
  endif()
  if(labels)
    set_tests_properties(${name} PROPERTIES LABELS "${labels}")
  endif()
endfunction()

ceac_add_unit_test(test_control GATE SOURCES unit/test_control.cpp LIBS ceac_control)
ceac_add_unit_test(test_trunk_angle GATE SOURCES unit/test_trunk_angle.cpp LIBS ceac_kinematics)
ceac_add_unit_test(test_util GATE SOURCES unit/test_util.cpp LIBS ceac_util)
# util/cli_checks.hpp, then the real tools' float flags (nan, inf); runs them on DDS domain 229.
ceac_add_unit_test(test_cli_checks NATIVE_ONLY SOURCES unit/test_cli_checks.cpp LIBS ceac_util)
add_dependencies(test_cli_checks ceac ceac-tracker ceac-controller)
ceac_add_unit_test(test_clock_offset GATE SOURCES unit/test_clock_offset.cpp LIBS ceac_clock)
ceac_add_unit_test(test_contracts GATE SOURCES unit/test_contracts.cpp LIBS ceac_contracts ceac_msgs)
if(CEAC_BUILD_EXPERIMENT)
  ceac_add_unit_test(test_replay SOURCES unit/test_replay.cpp LIBS ceac_replay ceac_test_support)
  add_dependencies(test_replay ceac)
  # The numeric flags of the laptop tools refuse NaN, infinities and nonsense by name.
  ceac_add_unit_test(test_cli_flags SOURCES unit/test_cli_flags.cpp LIBS ceac_util ceac_test_support)
  add_dependencies(test_cli_flags ceac ceac-mocap ceac-clock)
  # A directory as --config, and the tracker's axes: the message names the file and the key.
  ceac_add_unit_test(test_config_paths SOURCES unit/test_config_paths.cpp LIBS ceac_test_support)
  add_dependencies(test_config_paths ceac ceac-mocap ceac-tracker ceac-controller)
endif()

add_test(NAME test_experiment_is_dds_free
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_experiment_dds_free.sh ${CMAKE_SOURCE_DIR})

# A header is reachable only through its own library's include root (ceac_target_headers): the
# same file compiles with ceac_kinematics' include directories and fails with ceac_util's.
foreach(case IN ITEMS kinematics util)
  add_test(NAME test_headers_reachable_by_linking_${case}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only
                   "-I$<JOIN:$<TARGET_PROPERTY:ceac_${case},INTERFACE_INCLUDE_DIRECTORIES>,;-I>"
                   -I${EIGEN3_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/build/include_kinematics.cpp
           COMMAND_EXPAND_LISTS)
endforeach()
set_tests_properties(test_headers_reachable_by_linking_util PROPERTIES PASS_REGULAR_EXPRESSION
                     "kinematics/trunk_angle.hpp: No such file")

# Domains 10..99 are handed out here; keep them unique.
# Domains 230..232: the --domain of ceac / ceac-task runs inside other tests (found probing the
# release): 231 test_protocol's finished-session resume, 232 test_task_service's exit checks.
ceac_add_dds_test(test_dds_roundtrip GATE DOMAIN 10 SOURCES dds/test_dds_roundtrip.cpp
                  LIBS ceac_dds ceac_test_support)

# The control loop as real processes (ceac-tracker, ceac-controller, ceac monitor). name:domain,
# and :gate for the safety cases CI also runs under the sanitizers (the services they start are
# instrumented too; udp_replay needs `ceac replay`, which is not in the Pi's set).
set(CEAC_LOOP_BINARIES ceac ceac-tracker ceac-controller)
foreach(case udp_replay:11 failsafe:12:gate garbage:13:gate params:14:gate sources:17:gate
        systemd:18)
  string(REPLACE ":" ";" parts ${case})
  list(GET parts 0 name)
  list(GET parts 1 domain)
  set(gate "")
  if("gate" IN_LIST parts)
    set(gate GATE)
  endif()
  ceac_add_dds_test(test_loop_${name} ${gate} DOMAIN ${domain}
                    SOURCES integration/test_loop_${name}.cpp
                    LIBS ceac_dds ceac_util ceac_test_support)
  add_dependencies(test_loop_${name} ${CEAC_LOOP_BINARIES})
endforeach()
# Domains 190..199: the clock probe and the operator's view of the link.
ceac_add_dds_test(test_clock_monitor DOMAIN 190 SOURCES dds/test_clock_monitor.cpp
                  LIBS ceac_dds ceac_test_support)
add_dependencies(test_clock_monitor ceac-clock)
# The monitor's warning of a recording gap in progress (issue 17): domain 222 (220..229).
ceac_add_dds_test(test_monitor_recording DOMAIN 222 SOURCES dds/test_monitor_recording.cpp
                  LIBS ceac_dds ceac_test_support)
# Two instances of one service on a domain: one row each, flagged (domain 229).
ceac_add_dds_test(test_monitor_duplicates GATE DOMAIN 229 SOURCES dds/test_monitor_duplicates.cpp
                  LIBS ceac_dds ceac_test_support)
ceac_add_dds_test(test_launch_restart DOMAIN 191 SOURCES integration/test_launch_restart.cpp
                  LIBS ceac_test_support)
add_dependencies(test_launch_restart ceac ceac-clock)
# Issue 16's tracker findings (6-9) and `ceac calibrate`; domains 170..179 are the tracker's.
ceac_add_dds_test(test_tracker_integrity DOMAIN 170 SOURCES integration/test_tracker_integrity.cpp
                  LIBS ceac_dds ceac_util ceac_test_support)
add_dependencies(test_tracker_integrity ${CEAC_LOOP_BINARIES})
# The tracker PC's OpenVR reader (deploy/tracker-pc) on a fake of the `openvr` bindings: its
# unit tests (Python), and end to end into ceac-tracker; domains 210..219 are the tracker PC's.
add_test(NAME test_tracker_pc_reader_py
         COMMAND python3 -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/tracker_pc)
set_tests_properties(test_tracker_pc_reader_py PROPERTIES LABELS "python;tracker-pc" TIMEOUT 120)
ceac_add_dds_test(test_tracker_pc_reader DOMAIN 210 SOURCES integration/test_tracker_pc_reader.cpp
                  LIBS ceac_dds ceac_util ceac_test_support)
add_dependencies(test_tracker_pc_reader ceac-tracker)
set_property(TEST test_tracker_pc_reader APPEND PROPERTY LABELS tracker-pc)
ceac_add_dds_test(test_launch DOMAIN 16 SOURCES integration/test_launch.cpp
                  LIBS ceac_dds ceac_test_support)
add_dependencies(test_launch ${CEAC_LOOP_BINARIES})
ceac_add_unit_test(test_control_loop GATE SOURCES unit/test_control_loop.cpp LIBS ceac_control)
ceac_add_unit_test(test_tracker_input GATE SOURCES unit/test_tracker_input.cpp LIBS ceac_hw_tracker ceac_hw_elbow)

add_subdirectory(hw)
add_subdirectory(controller)
if(CEAC_BUILD_EXPERIMENT)
  add_subdirectory(security)
  add_subdirectory(analysis)
  add_subdirectory(tasks)
  add_subdirectory(sim)
  add_subdirectory(protocol)
  add_subdirectory(simrt)
  add_subdirectory(recording)
  add_subdirectory(demo)
  add_subdirectory(mocap)
  add_subdirectory(twohost)
endif()

if(CEAC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The systemd units (deploy/systemd) against systemd-analyze, with the build tree's binaries, and
# the Debian packages; both need every service (not the Pi's set alone).
if(CEAC_BUILD_EXPERIMENT)
  add_test(NAME test_systemd_units
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd/verify_units.sh
                   ${CMAKE_BINARY_DIR}/deploy/systemd/build)
  set_tests_properties(test_systemd_units PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME test_packages COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd/check_packages.sh
                                      ${CMAKE_BINARY_DIR})
  set_tests_properties(test_packages PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
endif()
