# What is to be flown: the scenario, its completion and validation, the flight envelope's
# feasibility, and the plausibility of what a vehicle hears against it.
skein_library(skein_mission SOURCES src/scenario.cpp src/keys.cpp src/completion.cpp src/feasibility.cpp src/plausibility.cpp
              DEPS skein_control)
