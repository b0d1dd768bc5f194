# The Pi and the laptop as two hosts in network namespaces, with link faults (issue 17). Needs
# root (ip netns); skipped with the reason elsewhere. nftables (Debian) for the loss faults.
find_package(SQLite3 REQUIRED)
ceac_add_dds_test(test_two_hosts DOMAIN 180 TIMEOUT 150 SOURCES test_two_hosts.cpp
                  LIBS ceac_dds ceac_util ceac_test_support SQLite::SQLite3)
add_dependencies(test_two_hosts ceac ceac-tracker ceac-controller ceac-logger)
# Its own namespaces, but real time: not alongside the other timing tests.
set_tests_properties(test_two_hosts PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
                                               RUN_SERIAL TRUE LABELS "two-host")
