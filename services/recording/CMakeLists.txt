# The DDS-typed side of the recording, kept out of experiment/ (which has no DDS types):
# ceac_recording_codec  CDR (de)serialization of every topic of common/dds/topics.hpp
# ceac_recording_export the export of a recorded session to the analysis' trial format
# ceac_recording_dds    `ceac play`: republishing a recording over DDS
# Headers keep the "recording/..." include prefix.
add_library(ceac_recording_codec INTERFACE)
ceac_target_headers(ceac_recording_codec recording ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_recording_codec INTERFACE ceac_dds ceac_msgs fastrtps fastcdr)

add_library(ceac_recording_export STATIC export.cpp clock_correction.cpp data_dictionary.cpp)
target_link_libraries(ceac_recording_export PUBLIC ceac_recording ceac_recording_codec ceac_clock
                                            PRIVATE ceac_contracts ceac_protocol
                                                    nlohmann_json::nlohmann_json)

add_library(ceac_recording_dds STATIC player.cpp)
target_link_libraries(ceac_recording_dds PUBLIC ceac_recording ceac_recording_codec ceac_dds)

# The IDL sources, compiled in: the logger stores them in every recording (table `idl`), so that a
# recording is read without the repository. Re-generated when an IDL file changes.
file(GLOB ceac_idl_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/idl/*.idl)
list(SORT ceac_idl_files)
set(ceac_idl_entries "")
foreach(idl ${ceac_idl_files})
  get_filename_component(idl_name ${idl} NAME)
  file(READ ${idl} idl_text)
  string(APPEND ceac_idl_entries "    {\"${idl_name}\", R\"ceacidl(${idl_text})ceacidl\"},\n")
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/idl_sources.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/recording/idl_sources.hpp @ONLY)
add_library(ceac_recording_schema INTERFACE)
target_include_directories(ceac_recording_schema INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ceac_recording_codec INTERFACE ceac_recording_schema)

# `ceac dump`: every field of every recorded sample by name (JSON lines / CSV).
add_library(ceac_recording_dump STATIC dump.cpp)
target_link_libraries(ceac_recording_dump PUBLIC ceac_recording ceac_recording_codec
                                          PRIVATE nlohmann_json::nlohmann_json)

# The git commit of the build (recording meta, export.json): refreshed at every build.
set(ceac_build_info_header ${CMAKE_CURRENT_BINARY_DIR}/generated/recording/build_info.hpp)
add_custom_target(ceac_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${ceac_build_info_header}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/BuildInfo.cmake
  BYPRODUCTS ${ceac_build_info_header}
  COMMENT "git commit -> build_info.hpp")
add_dependencies(ceac_recording_export ceac_build_info)
add_dependencies(ceac_recording_dump ceac_build_info)
