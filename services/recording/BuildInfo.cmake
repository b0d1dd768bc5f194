# Run at every build (target ceac_build_info): writes OUT with the source tree's git commit, and
# rewrites it only when the commit (or the dirty flag) changed, so nothing recompiles otherwise.
set(commit "unknown")
set(dirty "0")
find_program(GIT git)
if(GIT)
  execute_process(COMMAND ${GIT} -C ${SRC} rev-parse HEAD OUTPUT_VARIABLE out
                  RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(rc EQUAL 0)
    set(commit "${out}")
    execute_process(COMMAND ${GIT} -C ${SRC} diff --quiet HEAD RESULT_VARIABLE changed
                    ERROR_QUIET)
    if(NOT changed EQUAL 0)
      set(dirty "1")
    endif()
  endif()
endif()
file(WRITE ${OUT}.tmp
     "#pragma once\n// Generated at build time by services/recording/BuildInfo.cmake: do not edit.\n"
     "#define CEAC_GIT_COMMIT \"${commit}\"\n#define CEAC_GIT_DIRTY ${dirty}\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
file(REMOVE ${OUT}.tmp)
