# skein-netem: the netfilter-queue delay line (docs/network.md, "On the wire").
add_executable(skein-netem main.cpp)
target_link_libraries(skein-netem PRIVATE skein_plant skein_process PkgConfig::NFQ)
skein_warnings(skein-netem)
