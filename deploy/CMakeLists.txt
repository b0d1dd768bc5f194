# What `cmake --install` (and the Debian packages, CPack) put on each host, by role:
#   pi:     ceac-tracker, ceac-controller, their configs in /etc/ceac, pi.xml, systemd units
#   laptop: ceac (the CLI), ceac-task, ceac-logger, ceac-sim, ceac-mocap, their configs,
#           laptop.xml and sim.xml, protocols, task paths and layouts, systemd units, the
#           tracker PC's reader (share/ceac/tracker-pc)
#   common: ceac-clock, which both hosts run (its units are in pi and laptop)
#   docs:   the documentation (share/doc/ceac), with either
# A target missing from this build (e.g. CEAC_BUILD_EXPERIMENT=OFF: the Pi's set) is skipped.
include(GNUInstallDirs)
# Absolute: /etc/ceac under the /usr prefix (GNUInstallDirs maps only the FULL variable to /etc).
set(CEAC_CONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/ceac)
set(CEAC_SHAREDIR ${CMAKE_INSTALL_DATADIR}/ceac)

function(ceac_install_programs component)
  foreach(t ${ARGN})
    if(TARGET ${t})
      install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT ${component})
    endif()
  endforeach()
endfunction()

ceac_install_programs(pi ceac-tracker ceac-controller)
ceac_install_programs(laptop ceac ceac-task ceac-logger ceac-sim ceac-mocap)
ceac_install_programs(common ceac-clock)

install(FILES controller.yaml tracker.yaml DESTINATION ${CEAC_CONFDIR} COMPONENT pi)
install(FILES profiles/pi.xml DESTINATION ${CEAC_SHAREDIR}/profiles COMPONENT pi)
# task.yaml's paths_dir / layouts_dir are relative to the file (../experiment/...), right in the
# source tree but not in /etc/ceac: the installed copy names the installed task data.
file(READ task.yaml CEAC_TASK_YAML)
string(REPLACE "../experiment/" "${CMAKE_INSTALL_FULL_DATADIR}/ceac/" CEAC_TASK_YAML
               "${CEAC_TASK_YAML}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/installed/task.yaml "${CEAC_TASK_YAML}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS task.yaml)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/installed/task.yaml mocap.yaml sim.yaml sim_study.yaml
        DESTINATION ${CEAC_CONFDIR} COMPONENT laptop)
install(FILES profiles/laptop.xml profiles/sim.xml DESTINATION ${CEAC_SHAREDIR}/profiles
        COMPONENT laptop)
install(DIRECTORY protocols DESTINATION ${CEAC_SHAREDIR} COMPONENT laptop)
# The tracker PC's OpenVR reader and its user unit (docs/tracker-pc.md): no package of ours runs
# there (Windows, or a SteamVR PC), so the laptop carries them for the lab to copy across.
install(PROGRAMS tracker-pc/ceac_openvr_reader.py DESTINATION ${CEAC_SHAREDIR}/tracker-pc
        COMPONENT laptop)
install(FILES tracker-pc/ceac-openvr-reader.service DESTINATION ${CEAC_SHAREDIR}/tracker-pc
        COMPONENT laptop)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/experiment/paths ${CMAKE_SOURCE_DIR}/experiment/layouts
        DESTINATION ${CEAC_SHAREDIR} COMPONENT laptop FILES_MATCHING PATTERN "*.csv")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT docs
        FILES_MATCHING PATTERN "*.md")

add_subdirectory(systemd)
