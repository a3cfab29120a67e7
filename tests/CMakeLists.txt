skein_add_test(test_plant SOURCES test_plant.cpp DEPS skein_plant)
skein_add_test(test_mpc_lqt SOURCES test_mpc_lqt.cpp DEPS skein_vehicle)
skein_add_test(test_controller SOURCES test_controller.cpp DEPS skein_vehicle skein_config)
skein_add_test(test_messages SOURCES test_messages.cpp DEPS skein_vehicle)
skein_add_test(test_formation SOURCES test_formation.cpp DEPS skein_vehicle)
skein_add_test(test_avoidance SOURCES test_avoidance.cpp DEPS skein_vehicle)
skein_add_test(test_safety SOURCES test_safety.cpp DEPS skein_vehicle)
skein_add_test(test_avoidance_e2e SOURCES test_avoidance_e2e.cpp DEPS skein_sim skein_config LABELS e2e)
skein_add_test(test_metrics SOURCES test_metrics.cpp DEPS skein_metrics skein_config)
skein_add_test(test_scenario SOURCES test_scenario.cpp DEPS skein_config)
skein_add_test(test_sim_e2e SOURCES test_sim_e2e.cpp DEPS skein_sim skein_config LABELS e2e)
skein_add_test(test_scale SOURCES test_scale.cpp DEPS skein_sim skein_config LABELS e2e)
add_dependencies(test_scenario skein)
skein_add_test(test_wire SOURCES test_wire.cpp DEPS skein_dds)
skein_add_test(test_dds SOURCES test_dds.cpp DEPS skein_dds skein_config LABELS dds)

# Multi-process integration tests: real skein-agent / skein-monitor processes on loopback,
# one DDS domain each. They share the two cores, so they run one at a time.
set(SKEIN_IT ${CMAKE_CURRENT_SOURCE_DIR}/integration)
foreach(t lockstep_equals_sim realtime_speed10 killed_follower refusals no_orphans netns_faults
          docker_compose avoidance_realtime leader_stop avoidance_property_rt wire_netem leader_lost monitor_killed chaos rejoin
          live_view readme_examples hostile secure wire_sweep clock_offset three_hosts mcap_run ros2_naming docker_source
          relay radio)
  add_test(NAME it_${t} COMMAND bash ${SKEIN_IT}/${t}.sh ${CMAKE_BINARY_DIR}/bin
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(it_${t} PROPERTIES TIMEOUT 240 LABELS "integration" RESOURCE_LOCK swarm
                       SKIP_RETURN_CODE 77)
endforeach()
# Real-time flights of 30 s, several in a row.
set_tests_properties(it_wire_sweep PROPERTIES TIMEOUT 600)
# The base image (debootstrap, first time) and the image built from source.
set_tests_properties(it_docker_source PROPERTIES TIMEOUT 1200)

# The benchmark comparison tool (bench/compare.sh), on one cheap benchmark.
if(SKEIN_BUILD_BENCH)
  add_test(NAME tool_bench_compare COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/compare_smoke.sh
           ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(tool_bench_compare PROPERTIES TIMEOUT 60 LABELS "tools")
endif()
skein_add_test(test_atmosphere SOURCES test_atmosphere.cpp DEPS skein_plant)
skein_add_test(test_estimator SOURCES test_estimator.cpp DEPS skein_sim skein_config)
# The separation property over 520 seeded scenarios, in four shards that ctest runs in
# parallel; and a bounded subset (40 cases each) under the network models at the grid's
# corners. scripts/separation_property.sh flies the whole grid.
skein_add_test(test_avoidance_property SOURCES test_avoidance_property.cpp DEPS skein_sim skein_config
               LABELS e2e property TIMEOUT 600 SHARDS 4)
foreach(net delay500 bursty60)
  add_test(NAME test_avoidance_property_${net} COMMAND test_avoidance_property --gtest_color=no
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(test_avoidance_property_${net} PROPERTIES TIMEOUT 600 LABELS "e2e;property"
                       ENVIRONMENT "SKEIN_PROPERTY_NETWORK=${net};SKEIN_PROPERTY_CASES=40")
endforeach()
skein_add_test(test_feasibility SOURCES test_feasibility.cpp DEPS skein_sim skein_config)
skein_add_test(test_network SOURCES test_network.cpp DEPS skein_vehicle)
skein_add_test(test_gathering SOURCES test_gathering.cpp DEPS skein_link)
skein_add_test(test_channel SOURCES test_channel.cpp DEPS skein_link)
skein_add_test(test_knots SOURCES test_knots.cpp DEPS skein_dds)
# skein sweep on a bounded, seeded grid.
add_test(NAME tool_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/sweep_smoke.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(tool_sweep PROPERTIES TIMEOUT 120 LABELS "tools")
skein_add_test(test_faults SOURCES test_faults.cpp DEPS skein_sim skein_config LABELS e2e)
skein_add_test(test_blackbox SOURCES test_blackbox.cpp DEPS skein_metrics skein_process skein_config)
# The scenario fuzz: 2400 seeded mutants of the shipped scenarios in two parallel halves.
skein_add_test(test_fuzz_scenarios SOURCES test_fuzz_scenarios.cpp
               DEPS skein_sim skein_config yaml-cpp nlohmann_json::nlohmann_json LABELS property fuzz SHARDS 2)
skein_add_test(test_schema SOURCES test_schema.cpp DEPS skein_config yaml-cpp)
# Every program's command line, case by case (exit status and message).
add_test(NAME tool_cli_cases COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli_cases.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(tool_cli_cases PROPERTIES TIMEOUT 120 LABELS "tools")
# skein plot: the figures a run calls for, one colour per vehicle across them.
add_test(NAME tool_plot_figures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/plot_figures.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(tool_plot_figures PROPERTIES TIMEOUT 180 LABELS "tools")
skein_add_test(test_plausibility SOURCES test_plausibility.cpp DEPS skein_vehicle skein_config LABELS e2e)
skein_add_test(test_reference_mode SOURCES test_reference_mode.cpp DEPS skein_sim skein_config LABELS e2e)
skein_add_test(test_security SOURCES test_security.cpp DEPS skein_dds skein_config)
add_dependencies(test_security skein)
# The tests' adversary: forged commands and samples on a swarm's domain (never installed).
add_executable(skein-hostile hostile/main.cpp)
target_link_libraries(skein-hostile PRIVATE skein_dds skein_config CLI11::CLI11 nlohmann_json::nlohmann_json)
skein_warnings(skein-hostile)
# A plain Cyclone participant listing what a domain's writers publish (it_ros2_naming).
add_executable(skein-dds-topics tools/dds_topics.c)
target_link_libraries(skein-dds-topics PRIVATE CycloneDDS::ddsc)
# The shipped scenarios fly as recorded in tests/golden/sim.sha256 (scripts/golden.sh).
add_test(NAME tool_golden COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/golden.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(tool_golden PROPERTIES TIMEOUT 180 LABELS "tools;e2e")
# The layer table of docs/architecture.md against every include (CMake enforces the same).
add_test(NAME tool_layers COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/layers.py ${CMAKE_SOURCE_DIR})
set_tests_properties(tool_layers PROPERTIES TIMEOUT 30 LABELS "tools")
# The MCAP writer against the specification, and its sample read by @mcap/core (npm, from
# tests/tools/mcap's lock file).
skein_add_test(test_mcap SOURCES test_mcap.cpp DEPS skein_link)
add_test(NAME tool_mcap_reader COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/mcap_reader.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(tool_mcap_reader PROPERTIES TIMEOUT 180 LABELS "tools" SKIP_RETURN_CODE 77)
# skein sim's flight.mcap decoded by @foxglove/omgidl-serialization and held to its CSV
# (skein run's: it_mcap_run).
add_test(NAME tool_mcap_flight COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/mcap_flight.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(tool_mcap_flight PROPERTIES TIMEOUT 300 LABELS "tools" SKIP_RETURN_CODE 77)
# ros2/skein_msgs, idl/ros2 and docker/compose*.yaml are what their scripts make now.
add_test(NAME tool_generated COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/generated.sh)
set_tests_properties(tool_generated PROPERTIES TIMEOUT 60 LABELS "tools")
skein_add_test(test_process SOURCES test_process.cpp DEPS skein_process)
