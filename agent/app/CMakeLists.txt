add_executable(skein-agent main.cpp)
target_link_libraries(skein-agent PRIVATE skein_dds skein_shell)
skein_warnings(skein-agent)
