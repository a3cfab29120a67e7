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

find_package(Threads REQUIRED)  # skein sim steps its vehicles on every core (sim/workers.hpp)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Eigen checks a run-time "no malloc" flag (tests/test_controller.cpp sets it around the
# control ticks). Defined for every target, so every translation unit sees one Eigen.
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # summary.json written and read with a JSON library

find_package(CycloneDDS REQUIRED)
find_package(OpenSSL 3 REQUIRED)  # DDS Security credentials checked before joining (dds/security.hpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(NFQ REQUIRED IMPORTED_TARGET libnetfilter_queue)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # the monitor's live view (--http)
pkg_check_modules(zstd REQUIRED IMPORTED_TARGET libzstd)  # flight.mcap's chunks (zstd, lz4)
pkg_check_modules(lz4 REQUIRED IMPORTED_TARGET liblz4)

# The rooms, lowest layer first (docs/architecture.md, "Layers"). Each library sees the
# headers of the libraries it links and nothing else: an include of a higher layer does not
# compile. The pure cores (plant to vehicle, metrics, sim) touch no DDS, clock or file but
# the black box's.
add_subdirectory(plant)    # skein_plant: the 6-DOF quadrotor, atmosphere, sensors, hover linearization
add_subdirectory(process)  # skein_process: exit codes, signals, logging, the command-line skeleton
add_subdirectory(link)     # skein_link: messages, bus, network model, link estimate, black box
add_subdirectory(control)  # skein_control: the control algorithms
add_subdirectory(mission)  # skein_mission: scenario, completion, feasibility, plausibility
add_subdirectory(vehicle)  # skein_vehicle: airframe, estimator, controller, vehicle step
add_subdirectory(config)   # skein_config: scenario YAML and its schema
add_subdirectory(monitor)  # skein_metrics: judging a flight (pure); and skein-monitor
add_subdirectory(sim)      # skein_sim: every vehicle in one process, no clock
# The DDS edge and the processes.
add_subdirectory(idl)      # skein_idl: the IDL's generated C
add_subdirectory(dds)      # skein_dds: conversions, RAII over the C API, QoS, rendezvous, histories
add_subdirectory(agent)    # skein-agent
add_subdirectory(relay)    # skein-relay: the states of many vehicles in one sample
add_subdirectory(cli)      # skein: validate, sim, run, plot, sweep, schema, keys
add_subdirectory(netem)    # skein-netem: a netfilter-queue delay line for real packets

if(SKEIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SKEIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
