# DDS-Security (docs/security.md): the lab material in-process, then the secured loop as real
# processes against participants without certificates, from another CA, or without a grant.
# Domains 110..129 are this directory's.
ceac_add_unit_test(test_lab_security SOURCES test_lab_security.cpp
                   LIBS ceac_security ceac_dds ceac_test_support)
ceac_add_dds_test(test_secure_loop DOMAIN 110 TIMEOUT 180 SOURCES test_secure_loop.cpp
                  LIBS ceac_dds ceac_security ceac_util ceac_test_support)
add_dependencies(test_secure_loop ceac ceac-tracker ceac-controller)
ceac_add_dds_test(test_participant_profile DOMAIN 111 SOURCES test_participant_profile.cpp
                  LIBS ceac_dds ceac_security ceac_test_support)
# The whole simulated study secured: test_demo_session (tests/demo) with every process on the
# lab's identities.
add_test(NAME test_demo_session_secure COMMAND test_demo_session)
set_tests_properties(test_demo_session_secure PROPERTIES
                     ENVIRONMENT "CEAC_TEST_DOMAIN=113;CEAC_TEST_SECURE=1" TIMEOUT 300)
