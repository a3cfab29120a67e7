# The controllers and the vehicle step: a pure library (no DDS, no clock, no files).
skein_library(skein_agent
  SOURCES src/attitude.cpp src/mpc.cpp src/lqt.cpp src/path.cpp src/messages.cpp src/consensus.cpp
          src/formation_reference.cpp src/airframe.cpp src/estimator.cpp src/feasibility.cpp src/network.cpp src/assignment.cpp src/leadership.cpp src/link.cpp src/controller.cpp
          src/formation.cpp src/avoidance.cpp src/safety.cpp src/scenario.cpp src/vehicle.cpp src/bus.cpp src/record.cpp src/plausibility.cpp
  DEPS skein_plant)
