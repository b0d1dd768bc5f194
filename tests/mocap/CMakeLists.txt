# ceac-mocap: the bridge logic directly, and the real executable over UDP (127.0.0.1) and DDS.
ceac_add_dds_test(test_mocap_service DOMAIN 46 TIMEOUT 90 SOURCES test_mocap_service.cpp
                  LIBS ceac_mocap_bridge ceac_dds ceac_test_support)
add_dependencies(test_mocap_service ceac-mocap)
