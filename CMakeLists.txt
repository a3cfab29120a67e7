cmake_minimum_required(VERSION 3.22)
project(skein VERSION 0.6.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SKEIN_BUILD_TESTS "Build the tests" ON)
option(SKEIN_BUILD_BENCH "Build the benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SkeinHelpers)
# Every program lands in build/bin, beside the shipped Cyclone configuration.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Eigen checks a run-time "no malloc" flag (tests/test_controller.cpp sets it around the
# control ticks). Defined for every target, so every translation unit sees one Eigen.
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # summary.json written and read with a JSON library

# Pure cores: no DDS, no clock, no files (see docs/architecture.md).
add_subdirectory(plant)
add_subdirectory(agent)
add_subdirectory(monitor)
add_subdirectory(config)
add_subdirectory(sim)
add_subdirectory(process)  # process helpers and the shells' skeleton: no middleware

# The DDS edge and the processes.
find_package(CycloneDDS REQUIRED)
find_package(OpenSSL 3 REQUIRED)  # DDS Security credentials checked before joining (dds/security.hpp)
add_subdirectory(idl)
add_subdirectory(dds)
add_subdirectory(agent/app)    # skein-agent: one vehicle, one process
find_package(PkgConfig REQUIRED)
pkg_check_modules(NFQ REQUIRED IMPORTED_TARGET libnetfilter_queue)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # the monitor's live view (--http)
add_subdirectory(monitor/app)  # skein-monitor
add_subdirectory(cli)          # skein: validate, sim, run, plot, sweep
add_subdirectory(netem)        # skein-netem: a netfilter-queue delay line for real packets

if(SKEIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SKEIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
