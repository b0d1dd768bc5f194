# ceac_add_idl_library(<target> IDL <files...>)
#
# Runs fastddsgen on each IDL file at build time (nothing generated is committed) and builds the
# generated C++ into a library target that services link. Generated headers are included as
# "<Name>.h" / "<Name>PubSubTypes.h".
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

function(ceac_add_idl_library target)
  cmake_parse_arguments(ARG "" "" "IDL" ${ARGN})
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  file(MAKE_DIRECTORY ${out_dir})
  set(all_sources)
  foreach(idl ${ARG_IDL})
    get_filename_component(idl_abs ${idl} ABSOLUTE)
    get_filename_component(idl_dir ${idl_abs} DIRECTORY)
    get_filename_component(name ${idl} NAME_WE)
    set(gen ${out_dir}/${name}.cxx ${out_dir}/${name}.h
            ${out_dir}/${name}PubSubTypes.cxx ${out_dir}/${name}PubSubTypes.h)
    add_custom_command(
      OUTPUT ${gen}
      COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -d ${out_dir} -I ${idl_dir} ${idl_abs}
      DEPENDS ${ARG_IDL}
      COMMENT "fastddsgen ${name}.idl"
      VERBATIM)
    list(APPEND all_sources ${gen})
  endforeach()
  add_library(${target} STATIC ${all_sources})
  # Generates the sources without compiling them (what clang-tidy needs: `make tidy`).
  add_custom_target(${target}_sources DEPENDS ${all_sources})
  target_include_directories(${target} PUBLIC ${out_dir})
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  # Generated code is not ours to warn about.
  target_compile_options(${target} PRIVATE -w)
  # Nor to sanitize: it is fastddsgen's, like the Debian libraries it calls, and its 16 sources
  # were the slowest of a sanitizer build. Our code that calls it stays instrumented.
  if(CEAC_SANITIZE_FLAGS)
    target_compile_options(${target} PRIVATE -fno-sanitize=all)
  endif()
endfunction()
