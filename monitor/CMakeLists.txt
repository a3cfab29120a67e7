# Metrics and the flight recorder: a pure library (streams in, numbers out).
skein_library(skein_metrics SOURCES src/metrics.cpp src/blackbox.cpp DEPS skein_agent nlohmann_json::nlohmann_json)
