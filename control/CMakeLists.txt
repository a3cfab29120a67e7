# The control algorithms, each a pure function or a value-type class with its params:
# attitude loop, MPC, LQT, path, formation, consensus, line-of-sight avoidance, the safety
# filter, slot assignment and leader election.
skein_library(skein_control
  SOURCES src/attitude.cpp src/mpc.cpp src/lqt.cpp src/path.cpp src/formation.cpp
          src/formation_reference.cpp src/consensus.cpp src/avoidance.cpp src/safety.cpp src/plan_tube.cpp src/motion_promise.cpp
          src/assignment.cpp src/leadership.cpp src/knots.cpp
  DEPS skein_link skein_plant)
