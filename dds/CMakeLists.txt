# The DDS edge: IDL <-> domain conversions, the RAII layer over the C API, the swarm's
# topics and QoS, the rendezvous, sample histories and outboxes. Links Cyclone; the pure cores never do.
skein_library(skein_dds SOURCES src/convert.cpp src/entity.cpp src/qos.cpp src/rendezvous.cpp
              src/sample_history.cpp src/outbox.cpp src/security.cpp src/startup.cpp src/cdr.cpp
              DEPS skein_mission skein_idl skein_process OpenSSL::Crypto)
# The shipped loopback configuration travels beside the executables.
configure_file(cyclonedds-loopback.xml ${CMAKE_BINARY_DIR}/bin/cyclonedds-loopback.xml COPYONLY)
configure_file(cyclonedds-loopback-multicast.xml ${CMAKE_BINARY_DIR}/bin/cyclonedds-loopback-multicast.xml COPYONLY)
