# The IDL compiled once into a static library (the generated C is built here only).
idlc_generate(TARGET skein_idl_generated FILES skein.idl DEFAULT_EXTENSIBILITY final)
add_library(skein_idl STATIC ${CMAKE_CURRENT_SOURCE_DIR}/idl_anchor.c)
target_link_libraries(skein_idl PRIVATE skein_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(skein_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
# The IDL's text for the MCAP schemas (skein_idl_text.hpp); CMake reconfigures when it changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/skein.idl)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/skein.idl SKEIN_IDL_TEXT)
configure_file(idl_text.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/skein_idl_text.hpp @ONLY)
# The same types under ROS 2's names (dds.naming: ros2), made from skein.idl by
# scripts/ros2_interfaces.py (ctest tool_ros2_interfaces keeps it current).
idlc_generate(TARGET skein_ros2_idl_generated FILES ros2/skein_msgs.idl DEFAULT_EXTENSIBILITY final)
target_link_libraries(skein_idl PRIVATE skein_ros2_idl_generated)
