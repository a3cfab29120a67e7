skein_library(skein_plant
  SOURCES src/quadrotor.cpp src/disturbance.cpp src/linearization.cpp
  DEPS Eigen3::Eigen)
