skein_library(skein_plant
  SOURCES src/quadrotor.cpp src/random.cpp src/atmosphere.cpp src/sensors.cpp src/linearization.cpp
  DEPS Eigen3::Eigen)
