add_executable(skein-monitor main.cpp)
target_link_libraries(skein-monitor PRIVATE skein_dds skein_metrics skein_shell PkgConfig::HTTPLIB)
skein_warnings(skein-monitor)
