# Scenario YAML loader: the only reader of scenario files.
skein_library(skein_config SOURCES src/loader.cpp src/schema.cpp src/suggest.cpp DEPS skein_agent yaml-cpp)
