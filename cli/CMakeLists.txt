add_executable(skein main.cpp run.cpp plot.cpp sweep.cpp keys.cpp)
target_link_libraries(skein PRIVATE skein_sim skein_config skein_process skein_dds CLI11::CLI11 nlohmann_json::nlohmann_json)
skein_warnings(skein)
# `skein run` starts these; they live beside it in build/bin.
add_dependencies(skein skein-agent skein-monitor)
