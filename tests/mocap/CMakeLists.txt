# ceac-mocap: the bridge logic directly, and the real executable over UDP (127.0.0.1) and DDS.
ceac_add_dds_test(test_mocap_service DOMAIN 46 TIMEOUT 90 SOURCES test_mocap_service.cpp
                  LIBS ceac_mocap_bridge ceac_dds ceac_test_support)
add_dependencies(test_mocap_service ceac-mocap)

# The NatNet parser against datagrams built from OptiTrack's layout. Built with the parser's own
# source under AddressSanitizer, so an over-read in the truncation / mutation tests aborts.
ceac_add_unit_test(test_natnet_protocol SOURCES test_natnet_protocol.cpp
                   ${CMAKE_SOURCE_DIR}/hw/mocap/natnet.cpp LIBS Eigen3::Eigen ceac_test_support)
# It compiles hw/mocap's source itself, so it takes that library's include root, not its link
# (and util's, for the header-only util/status.hpp).
target_include_directories(test_natnet_protocol
                           PRIVATE $<TARGET_PROPERTY:ceac_hw_mocap,INTERFACE_INCLUDE_DIRECTORIES>
                                   $<TARGET_PROPERTY:ceac_util,INTERFACE_INCLUDE_DIRECTORIES>)
# Under CEAC_SANITIZE=thread (make tsan) AddressSanitizer cannot be added; the ASan build
# (make asan) instruments it anyway.
if(CEAC_SANITIZE STREQUAL "")
  target_compile_options(test_natnet_protocol PRIVATE -fsanitize=address,undefined
                                                      -fno-sanitize-recover=all)
  target_link_options(test_natnet_protocol PRIVATE -fsanitize=address,undefined)
endif()

# The NatNet client (handshake, keep-alives, versions, model definitions) against a fake Motive
# on 127.0.0.1 that streams only to connected clients that keep the link alive.
ceac_add_unit_test(test_natnet_client SOURCES test_natnet_client.cpp
                   LIBS ceac_mocap_bridge ceac_hw_mocap ceac_test_support)

# ceac-mocap itself against the fake Motive (unicast handshake, pen by name) over DDS.
ceac_add_dds_test(test_mocap_natnet DOMAIN 145 TIMEOUT 60 SOURCES test_mocap_natnet.cpp
                  LIBS ceac_dds ceac_util ceac_test_support)
add_dependencies(test_mocap_natnet ceac-mocap)
