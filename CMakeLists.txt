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

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra)

# Software version string baked into binaries and recordings.
add_compile_definitions(CEAC_VERSION="${PROJECT_VERSION}")
set(CEAC_SOURCE_DIR ${CMAKE_SOURCE_DIR})

include(idl/FastDdsGen.cmake)
add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(hw)
add_subdirectory(experiment)
add_subdirectory(services)
add_subdirectory(deploy)

if(CEAC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Debian packages per host role: `make packages` (deploy/packaging/CPackConfig.cmake).
include(deploy/packaging/CPackConfig.cmake)
