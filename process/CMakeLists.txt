# Process helpers every program shares (exit codes, signals, logging, the DDS configuration
# file's location): no middleware, so the DDS-free programs link it without Cyclone.
skein_library(skein_process SOURCES src/process.cpp DEPS)
target_compile_definitions(skein_process PRIVATE
  SKEIN_DEFAULT_DDS_CONFIG="${CMAKE_SOURCE_DIR}/dds/cyclonedds-loopback.xml")

# The shared skeleton of the process shells (command line, scenario, guarded run) and the
# vehicle's black box.
skein_library(skein_shell SOURCES src/shell.cpp src/blackbox.cpp DEPS skein_process skein_config CLI11::CLI11 nlohmann_json::nlohmann_json)
# The version every program prints (--version): the project's, and the git revision the
# build was configured at.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE SKEIN_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SKEIN_GIT_REVISION)
  set(SKEIN_GIT_REVISION "unknown")
endif()
target_compile_definitions(skein_shell PRIVATE SKEIN_VERSION="${PROJECT_VERSION}"
                           SKEIN_GIT_REVISION="${SKEIN_GIT_REVISION}")
