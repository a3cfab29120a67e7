# skein-agent: one vehicle, one process (its plant, estimator and controller over DDS).
add_executable(skein-agent main.cpp)
target_link_libraries(skein-agent PRIVATE skein_dds skein_vehicle skein_config skein_process)
skein_warnings(skein-agent)
