cmake_minimum_required(VERSION 3.25)
project(binpick VERSION 0.1.0 LANGUAGES CXX)

# Release unless the caller asks otherwise: the tools and benchmarks are meant to be fast.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BINPICK_BUILD_TESTS "Build the test suite" ON)
option(BINPICK_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(BINPICK_WERROR "Treat warnings as errors" OFF)

# ccache when present: a rebuild after a branch switch costs seconds, not minutes.
find_program(BINPICK_CCACHE ccache)
if(BINPICK_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${BINPICK_CCACHE}")
endif()

include(cmake/BinpickTargets.cmake)
include(cmake/BinpickPcl.cmake)
binpick_link_package_headers()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(module/spec)
add_subdirectory(module/core)
add_subdirectory(geometry)
add_subdirectory(sensor)
add_subdirectory(grasp)
add_subdirectory(perception)
add_subdirectory(datasets)
add_subdirectory(planning)
add_subdirectory(cell)
add_subdirectory(subsystems)
add_subdirectory(evaluation)
add_subdirectory(module/sim)
add_subdirectory(tools)
binpick_check_links()

# The installed library: headers under include/binpick/, the static libraries under lib/, and
# lib/cmake/binpick/binpickConfig.cmake with the same binpick:: targets (examples/consumer).
include(CMakePackageConfigHelpers)
install(EXPORT binpickTargets NAMESPACE binpick:: DESTINATION lib/cmake/binpick)
configure_package_config_file(cmake/binpickConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/binpickConfig.cmake
                              INSTALL_DESTINATION lib/cmake/binpick)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/binpickConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/binpickConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/binpickConfigVersion.cmake
              cmake/BinpickPcl.cmake
        DESTINATION lib/cmake/binpick)

if(BINPICK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BINPICK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
