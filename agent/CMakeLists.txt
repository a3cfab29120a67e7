# The controllers and the vehicle step: a pure library (no DDS, no clock, no files).
skein_library(skein_agent
  SOURCES src/attitude.cpp src/mpc.cpp src/lqt.cpp src/reference.cpp src/messages.cpp
          src/formation.cpp src/avoidance.cpp src/scenario.cpp src/vehicle.cpp src/bus.cpp
  DEPS skein_plant)
