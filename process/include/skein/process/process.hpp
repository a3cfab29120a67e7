// What every skein process shell shares: exit codes, stop signals, log lines, where the
// programs live and which DDS configuration they use. No middleware: `skein validate` and
// `skein sim` link this without Cyclone.
#pragma once

#include <cstdarg>
#include <string>

namespace skein::process {

// Exit status of every skein program (README):
constexpr int kExitPass = 0;          // ran, every pass criterion held
constexpr int kExitFail = 1;          // ran, a pass criterion failed
constexpr int kExitBadInput = 2;      // bad scenario or usage, or refused by the swarm
constexpr int kExitError = 3;         // runtime failure: DDS error, timeout, peer missing
constexpr int kExitInterrupted = 130; // stopped by SIGINT/SIGTERM (outputs flushed)

/// The folder of the running executable (/proc/self/exe), "." if unknown. The programs and
/// the shipped Cyclone configuration live together in build/bin.
std::string executable_dir();

/// Points CYCLONEDDS_URI at the shipped loopback configuration unless the user has set it
/// (children inherit it). Looks beside the executable first (the build copies it there),
/// then in the source tree. Returns the configuration in use.
std::string use_default_dds_config();

/// SIGINT/SIGTERM set a flag (checked by the loops); SIGPIPE is ignored.
void install_stop_handlers();
bool stop_requested();

/// "name: message" on stderr, with the wall-clock time; printf-style.
void set_log_name(const std::string& name);
void log(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace skein::process
