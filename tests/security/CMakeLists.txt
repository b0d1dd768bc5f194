# DDS-Security (docs/security.md): the lab material in-process, then the secured loop as real
# processes against participants without certificates, from another CA, or without a grant.
# Domains 110..129 are this directory's.
ceac_add_unit_test(test_lab_security SOURCES test_lab_security.cpp
                   LIBS ceac_security ceac_dds ceac_test_support)
