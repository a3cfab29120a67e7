add_executable(skein-agent main.cpp)
target_link_libraries(skein-agent PRIVATE skein_dds skein_config CLI11::CLI11)
skein_warnings(skein-agent)
