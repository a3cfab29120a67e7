# skein-relay: many vehicles' states in one sample (docs/scale.md, "The relay").
add_executable(skein-relay main.cpp)
target_link_libraries(skein-relay PRIVATE skein_dds skein_config skein_process)
skein_warnings(skein-relay)
