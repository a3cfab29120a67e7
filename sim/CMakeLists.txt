# The single-process runner (pure: streams in and out, no clock).
skein_library(skein_sim SOURCES src/sim.cpp src/workers.cpp DEPS skein_vehicle skein_metrics Threads::Threads)
