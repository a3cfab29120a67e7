# Scenario files: the YAML loader (the only reader of scenario files) and the key schema.
skein_library(skein_config SOURCES src/loader.cpp DEPS skein_mission skein_process yaml-cpp)
