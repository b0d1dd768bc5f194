cmake_minimum_required(VERSION 3.25)
project(ceac_platform VERSION 0.1.0 LANGUAGES CXX)

# Installed as Debian installs: binaries in /usr/bin, configs in /etc/ceac (deploy/CMakeLists.txt).
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Every executable lands in build/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(CEAC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CEAC_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
# OFF: only what the prosthesis Pi runs (common/, hw/, ceac-tracker, ceac-controller, a `ceac`
# with monitor / launch / bench, and the tests of those), without looking for OpenCV or PLplot.
option(CEAC_BUILD_EXPERIMENT "Build experiment/ and the laptop's services" ON)
option(CEAC_WERROR "Treat compiler warnings in project code as errors" OFF)
set(CEAC_SANITIZE "" CACHE STRING "Sanitizers for project code: empty, address,undefined or thread")
set_property(CACHE CEAC_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra)
if(CEAC_WERROR)
  add_compile_options(-Werror)
endif()
# Set before any target, so every project target (libraries, services, tests) is instrumented;
# the Debian libraries (Fast DDS, spdlog, GoogleTest, ...) are not.
if(CEAC_SANITIZE STREQUAL "address,undefined")
  # -fno-sanitize-recover: a UBSan finding aborts the process, so the test fails. No `vptr`
  # check: it needs the dynamic type of every polymorphic call and cost 40 % of the compile
  # time (GCC 12, test_dds_roundtrip.cpp at -O1: 195 s with it, 138 s without).
  set(CEAC_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize=vptr
                          -fno-sanitize-recover=all -fno-omit-frame-pointer)
elseif(CEAC_SANITIZE STREQUAL "thread")
  set(CEAC_SANITIZE_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
elseif(NOT CEAC_SANITIZE STREQUAL "")
  message(FATAL_ERROR "CEAC_SANITIZE='${CEAC_SANITIZE}': use '', 'address,undefined' or 'thread'")
endif()
if(CEAC_SANITIZE_FLAGS)
  # -Og -g1 after the build type's -O2 -g: GCC's optimiser is slow on instrumented code. Measured
  # on test_dds_roundtrip.cpp (2 cores, load 5-7; docs/quality.md): plain -O2 -g 62 s; ASan+UBSan
  # at -O2 -g 250 s, at -Og -g1 69 s; TSan at -O2 -g 68 s, at -Og -g1 39 s. -g1 keeps the line
  # tables that the sanitizers' stack traces need.
  add_compile_options(${CEAC_SANITIZE_FLAGS} -Og -g1)
  # GCC's -Wmaybe-uninitialized reports false positives under the sanitizers' instrumentation
  # (GCC 12: inside <regex>, included by Fast DDS's Log.hpp; the GCC manual warns of it). The
  # release build (`make test`, -Werror) keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(${CEAC_SANITIZE_FLAGS})
endif()

# Software version string baked into binaries and recordings.
add_compile_definitions(CEAC_VERSION="${PROJECT_VERSION}")
set(CEAC_SOURCE_DIR ${CMAKE_SOURCE_DIR})

# A library's headers are reachable only by linking it: each library gets its own include root in
# the build tree holding one link, <prefix> -> its source folder, so `#include "dds/health.hpp"`
# compiles only in a target that links ceac_dds (not in one that links any other common/ library).
function(ceac_target_headers target prefix dir)
  set(root ${CMAKE_BINARY_DIR}/include/${target})
  file(MAKE_DIRECTORY ${root})
  if(NOT EXISTS ${root}/${prefix})
    file(CREATE_LINK ${dir} ${root}/${prefix} SYMBOLIC)
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${root})
  else()
    target_include_directories(${target} PUBLIC ${root})
  endif()
endfunction()

include(idl/FastDdsGen.cmake)
add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(hw)
if(CEAC_BUILD_EXPERIMENT)
  add_subdirectory(experiment)
endif()
add_subdirectory(services)
add_subdirectory(deploy)

if(CEAC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Debian packages per host role: `make packages` (deploy/packaging/CPackConfig.cmake).
include(deploy/packaging/CPackConfig.cmake)
