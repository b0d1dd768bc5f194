# Debian packages per host role (docs/deployment.md): in a build directory configured with the
# default prefix (/usr), `cpack -G DEB` (or `make packages`) writes
#   ceac-pi_<version>_<arch>.deb      the prosthesis Pi: tracker, controller, their configs, units
#   ceac-laptop_<version>_<arch>.deb  the lab laptop: CLI, task server, logger, sim, mocap
#   ceac-common_<version>_<arch>.deb  what both hosts run: ceac-clock (the clock probe)
#   ceac-doc_<version>_all.deb        the documentation
# Dependencies on the Debian libraries they link are computed by dpkg-shlibdeps.
include(GNUInstallDirs)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL pi laptop common docs)
set(CPACK_PACKAGE_NAME ceac)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "CEAC platform maintainers <ceac@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Compensation Effect Amplification Control: prosthesis control research platform")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PI_PACKAGE_NAME ceac-pi)
set(CPACK_DEBIAN_LAPTOP_PACKAGE_NAME ceac-laptop)
set(CPACK_DEBIAN_DOCS_PACKAGE_NAME ceac-doc)
set(CPACK_DEBIAN_COMMON_PACKAGE_NAME ceac-common)
set(CPACK_DEBIAN_DOCS_PACKAGE_ARCHITECTURE all)
# Both hosts' units start ceac-clock, which ceac-common ships once (one file in two packages
# would conflict on a machine that installs both).
set(CPACK_DEBIAN_PI_PACKAGE_DEPENDS "adduser, ceac-common (= ${PROJECT_VERSION})")
set(CPACK_DEBIAN_LAPTOP_PACKAGE_DEPENDS "adduser, ceac-common (= ${PROJECT_VERSION})")
set(CPACK_COMPONENT_COMMON_DESCRIPTION "CEAC services both hosts run (ceac-clock, the clock probe)")
set(CPACK_COMPONENT_PI_DESCRIPTION "CEAC services of the prosthesis computer (tracker, controller)")
set(CPACK_COMPONENT_LAPTOP_DESCRIPTION
    "CEAC services and tools of the lab laptop (task, logger, sim, mocap, ceac)")
# Configs in /etc/ceac are conffiles: an upgrade keeps a lab's edits.
set(CEAC_CONF ${CMAKE_INSTALL_FULL_SYSCONFDIR}/ceac)
file(WRITE ${CMAKE_BINARY_DIR}/packaging/pi/conffiles
     "${CEAC_CONF}/controller.yaml\n${CEAC_CONF}/tracker.yaml\n")
file(WRITE ${CMAKE_BINARY_DIR}/packaging/laptop/conffiles
     "${CEAC_CONF}/task.yaml\n${CEAC_CONF}/mocap.yaml\n${CEAC_CONF}/sim.yaml\n"
     "${CEAC_CONF}/sim_study.yaml\n")
set(CPACK_DEBIAN_PI_PACKAGE_CONTROL_EXTRA ${CMAKE_SOURCE_DIR}/deploy/packaging/postinst
                                          ${CMAKE_BINARY_DIR}/packaging/pi/conffiles)
set(CPACK_DEBIAN_LAPTOP_PACKAGE_CONTROL_EXTRA ${CMAKE_SOURCE_DIR}/deploy/packaging/postinst
                                              ${CMAKE_BINARY_DIR}/packaging/laptop/conffiles)
# /etc/ceac is an absolute destination: install everything through DESTDIR, at the real paths.
set(CPACK_SET_DESTDIR ON)
include(CPack)
