# What travels between vehicles and what is kept of it: the messages, the in-process bus and
# its network model, the receiver's link estimate, the black box (its record format, writer
# and reader) and the MCAP container writer. Pure but for the files those two write.
skein_library(skein_link
  SOURCES src/messages.cpp src/neighbours.cpp src/gathering.cpp src/network.cpp src/bus.cpp src/link_estimate.cpp src/record.cpp src/blackbox.cpp
          src/mcap.cpp src/channel.cpp
  DEPS Eigen3::Eigen PkgConfig::zstd PkgConfig::lz4)
