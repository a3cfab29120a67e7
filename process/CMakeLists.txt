# The base every program shares: exit codes, signals, logging, the DDS configuration file's
# location, "did you mean", and the command-line skeleton (--help, --version, run guarded).
# No middleware and no scenario, so the smallest program (skein-netem) links only this.
skein_library(skein_process SOURCES src/process.cpp src/suggest.cpp src/shell.cpp
              DEPS CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(skein_process PRIVATE
  SKEIN_DEFAULT_DDS_CONFIG="${CMAKE_SOURCE_DIR}/dds/cyclonedds-loopback.xml")
# The version every program prints (--version): the project's, and the git revision the
# build was configured at.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE SKEIN_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SKEIN_GIT_REVISION)
  set(SKEIN_GIT_REVISION "unknown")
endif()
target_compile_definitions(skein_process PRIVATE SKEIN_VERSION="${PROJECT_VERSION}"
                           SKEIN_GIT_REVISION="${SKEIN_GIT_REVISION}")
