# The DDS edge: IDL <-> domain conversions, the RAII layer over the C API, the swarm's
# topics/QoS/rendezvous, and the two processes. Links Cyclone; the pure cores never do.
skein_library(skein_dds SOURCES src/convert.cpp src/entity.cpp src/swarm.cpp src/process.cpp
              DEPS skein_agent skein_idl)
target_compile_definitions(skein_dds PRIVATE
  SKEIN_DEFAULT_DDS_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-loopback.xml")
# The shipped loopback configuration travels beside the executables.
configure_file(cyclonedds-loopback.xml ${CMAKE_BINARY_DIR}/bin/cyclonedds-loopback.xml COPYONLY)
