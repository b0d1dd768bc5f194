# Cross-builds for the prosthesis Pi (Debian 12 arm64) on an amd64 Debian 12 host:
#
#   deploy/tools/make_arm64_sysroot.sh build-arm64-sysroot
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake \
#     -DCEAC_BUILD_EXPERIMENT=OFF -DCEAC_BUILD_BENCHMARKS=OFF
#
# or `make pi-arm64` (docs/deployment.md, "Cross-building for the Pi"). Needs the Debian packages
# g++-aarch64-linux-gnu (compiler), qemu-user-static (tests) and the host's fastddsgen (IDL).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# The sysroot made by deploy/tools/make_arm64_sysroot.sh: -DCEAC_ARM64_SYSROOT=DIR, else
# $CEAC_ARM64_SYSROOT, else build-arm64-sysroot in the source tree. try_compile projects read
# this file again: CMAKE_TRY_COMPILE_PLATFORM_VARIABLES hands them the value.
if(NOT CEAC_ARM64_SYSROOT)
  if(DEFINED ENV{CEAC_ARM64_SYSROOT})
    set(CEAC_ARM64_SYSROOT $ENV{CEAC_ARM64_SYSROOT})
  else()
    get_filename_component(CEAC_ARM64_SYSROOT ${CMAKE_CURRENT_LIST_DIR}/../build-arm64-sysroot
                           ABSOLUTE)
  endif()
endif()
set(CEAC_ARM64_SYSROOT ${CEAC_ARM64_SYSROOT} CACHE PATH "arm64 sysroot (make_arm64_sysroot.sh)")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES CEAC_ARM64_SYSROOT)
if(NOT EXISTS ${CEAC_ARM64_SYSROOT}/.ceac-sysroot)
  message(FATAL_ERROR "No arm64 sysroot at ${CEAC_ARM64_SYSROOT}: run "
                      "deploy/tools/make_arm64_sysroot.sh ${CEAC_ARM64_SYSROOT}")
endif()

# The compiler takes libc, libstdc++ and every library from the sysroot (--sysroot); Debian's
# cross g++ also searches its multiarch directory there (usr/include/aarch64-linux-gnu, where
# fastcdr/config.h is). The package configs in the sysroot refer to ${CMAKE_SYSROOT}/usr.
set(CMAKE_SYSROOT ${CEAC_ARM64_SYSROOT})
set(CMAKE_FIND_ROOT_PATH ${CEAC_ARM64_SYSROOT})
# Programs (fastddsgen, ccache) are the build host's; libraries, headers, packages the Pi's.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The sysroot has no ld.so.cache / ld.so.conf: the linker finds the libraries' own dependencies
# (libtinyxml2, libfoonathan_memory, libsqlite3, ...) through -rpath-link.
set(_ceac_libdirs ${CEAC_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu ${CEAC_ARM64_SYSROOT}/usr/lib)
foreach(_dir ${_ceac_libdirs})
  string(APPEND CMAKE_EXE_LINKER_FLAGS_INIT " -Wl,-rpath-link,${_dir}")
  string(APPEND CMAKE_SHARED_LINKER_FLAGS_INIT " -Wl,-rpath-link,${_dir}")
endforeach()

# pkg-config (libgpiod, libsystemd) reads the sysroot's .pc files and prefixes their paths.
set(ENV{PKG_CONFIG_SYSROOT_DIR} ${CEAC_ARM64_SYSROOT})
set(ENV{PKG_CONFIG_LIBDIR}
    "${CEAC_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${CEAC_ARM64_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# Tests (and GoogleTest's test discovery) run the arm64 executables under qemu-user, with the
# sysroot as the dynamic loader's root.
find_program(CEAC_QEMU_AARCH64 qemu-aarch64-static)
if(CEAC_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${CEAC_QEMU_AARCH64} -L ${CEAC_ARM64_SYSROOT})
endif()
