# The lab's DDS-Security material (CAs, identities, signed governance and permissions) with
# OpenSSL's C API; knows nothing of DDS (docs/security.md).
find_package(OpenSSL REQUIRED)
add_library(ceac_security STATIC lab_security.cpp)
target_include_directories(ceac_security PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(ceac_security PUBLIC ceac_util PRIVATE OpenSSL::SSL OpenSSL::Crypto)
