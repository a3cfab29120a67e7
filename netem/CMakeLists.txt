# skein-netem: the netfilter-queue delay line (docs/network.md, "On the wire").
add_executable(skein-netem main.cpp)
target_link_libraries(skein-netem PRIVATE skein_plant skein_link skein_process nlohmann_json::nlohmann_json PkgConfig::NFQ)
skein_warnings(skein-netem)
