# The monitor's judging (metrics and the flight recorder): pure, streams in and numbers out.
skein_library(skein_metrics SOURCES src/metrics.cpp src/timeseries.cpp src/flight_mcap.cpp DEPS skein_mission nlohmann_json::nlohmann_json)
# skein-monitor: the process that watches a swarm over DDS.
add_executable(skein-monitor main.cpp)
target_link_libraries(skein-monitor PRIVATE skein_dds skein_metrics skein_config skein_process PkgConfig::HTTPLIB)
skein_warnings(skein-monitor)
