# One vehicle: its airframe (plant, sensors, wind), its estimator, its controller and the
# step that joins them. Pure: no DDS, no clock, no files.
skein_library(skein_vehicle SOURCES src/airframe.cpp src/estimator.cpp src/controller.cpp src/vehicle.cpp
              DEPS skein_mission)
