# systemd units, twice: with the install paths (installed to lib/systemd/system), and with the
# build tree's paths, which `systemd-analyze verify` checks in the test suite (tests/systemd).
include(GNUInstallDirs)
set(CEAC_UNITS ceac-controller ceac-tracker ceac-task ceac-logger ceac-mocap ceac-clock
               ceac-clock-reference)
set(CEAC_TARGETS ceac-pi.target ceac-laptop.target)

foreach(variant install build)
  if(variant STREQUAL "install")
    set(CEAC_BINDIR ${CMAKE_INSTALL_FULL_BINDIR})
    set(CEAC_CONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/ceac)
    set(CEAC_DATADIR ${CMAKE_INSTALL_FULL_DATADIR}/ceac)
    set(CEAC_DOCDIR ${CMAKE_INSTALL_FULL_DOCDIR})
  else()
    set(CEAC_BINDIR ${CMAKE_BINARY_DIR}/bin)
    set(CEAC_CONFDIR ${CMAKE_SOURCE_DIR}/deploy)
    set(CEAC_DATADIR ${CMAKE_SOURCE_DIR}/deploy)
    set(CEAC_DOCDIR ${CMAKE_SOURCE_DIR}/docs)
  endif()
  foreach(unit ${CEAC_UNITS})
    configure_file(${unit}.service.in ${CMAKE_CURRENT_BINARY_DIR}/${variant}/${unit}.service @ONLY)
  endforeach()
  foreach(target ${CEAC_TARGETS})
    configure_file(${target} ${CMAKE_CURRENT_BINARY_DIR}/${variant}/${target} COPYONLY)
  endforeach()
endforeach()

set(CEAC_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "Where systemd units are installed")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-controller.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-tracker.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-clock.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-pi.target
        DESTINATION ${CEAC_SYSTEMD_UNITDIR} COMPONENT pi)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-task.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-logger.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-mocap.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-clock-reference.service
              ${CMAKE_CURRENT_BINARY_DIR}/install/ceac-laptop.target
        DESTINATION ${CEAC_SYSTEMD_UNITDIR} COMPONENT laptop)
