add_executable(skein main.cpp)
target_link_libraries(skein PRIVATE skein_sim skein_config CLI11::CLI11)
skein_warnings(skein)
