add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE skein_sim skein_config skein_process skein_dds benchmark::benchmark)
target_compile_definitions(bench_core PRIVATE SKEIN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
skein_warnings(bench_core)
# The leader's bytes per step in both reference modes, sized by Cyclone (bench/swarm_bench.sh).
add_executable(bench_leader_bytes leader_bytes.cpp)
target_link_libraries(bench_leader_bytes PRIVATE skein_dds skein_vehicle skein_config CLI11::CLI11)
skein_warnings(bench_leader_bytes)
# One state sample's hop split into arrival (receive thread) and take (waitset wake-up).
add_executable(bench_hop hop.cpp)
target_link_libraries(bench_hop PRIVATE skein_dds CLI11::CLI11)
skein_warnings(bench_hop)
