add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE skein_sim skein_config skein_shell benchmark::benchmark)
target_compile_definitions(bench_core PRIVATE SKEIN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
skein_warnings(bench_core)
