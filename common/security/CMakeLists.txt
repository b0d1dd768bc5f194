# The lab's DDS-Security material (CAs, identities, signed governance and permissions) with
# OpenSSL's C API; knows nothing of DDS (docs/security.md).
find_package(OpenSSL REQUIRED)
add_library(ceac_security STATIC lab_security.cpp)
ceac_target_headers(ceac_security security ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_security PUBLIC ceac_util PRIVATE OpenSSL::SSL OpenSSL::Crypto)
