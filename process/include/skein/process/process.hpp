// What every skein process shell shares: exit codes, stop signals, log lines, where the
// programs live and which DDS configuration they use. No middleware: `skein validate` and
// `skein sim` link this without Cyclone.
#pragma once

#include <cstdarg>
#include <cstddef>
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

/// A file that tells others this process has joined its swarm (container healthchecks,
/// scripts that wait): made whole by mark() (written aside, then renamed), removed when the
/// object is destroyed. An empty path: nothing is made.
class ReadyFile {
 public:
  explicit ReadyFile(std::string path) : path_(std::move(path)) {}
  ~ReadyFile();
  ReadyFile(const ReadyFile&) = delete;
  ReadyFile& operator=(const ReadyFile&) = delete;
  /// Returns "" or why the file could not be made.
  std::string mark();

 private:
  std::string path_;
  bool made_ = false;
};

/// A file's whole content ("" when it cannot be read).
std::string read_text(const std::string& path);

/// Points CYCLONEDDS_URI at the shipped loopback configuration unless the user has set it
/// (children inherit it): cyclonedds-loopback.xml, or with `multicast`
/// cyclonedds-loopback-multicast.xml (discovery and data by multicast on lo). Looks beside
/// the executable first (the build copies them there), then in the source tree. For a swarm
/// of more than kSlowHeartbeatsBeyond vehicles it adds kSlowHeartbeats to it. A
/// CYCLONEDDS_URI that names the shipped loopback file gets its multicast twin with
/// `multicast`. Returns the configuration in use.
std::string use_default_dds_config(std::size_t vehicles = 0, bool multicast = false);
/// Whether the configuration `uri` (as use_default_dds_config returns it) is the shipped
/// multicast one; a user's own configuration counts as unicast.
bool delivers_by_multicast(const std::string& uri);

/// Why this process cannot fly with multicast, or "": the loopback interface must be up
/// and say it carries multicast (IFF_MULTICAST, which Linux's lo lacks until `ip link set
/// lo multicast on`, done only inside a network namespace of one's own), and a
/// CYCLONEDDS_URI the user set must name one of the shipped loopback files.
std::string multicast_refusal();

/// Why a TCP server cannot listen on 127.0.0.1:port, or "": the port is bound and released
/// at once (with SO_REUSEADDR, as the live view binds), so that a launcher refuses a busy
/// port before it starts anything.
std::string tcp_port_refusal(int port);

/// Reliable writers heartbeat every 500 ms instead of Cyclone's 100 ms (and never more often
/// than every 100 ms), as an inline fragment after the configuration file. At 96 processes
/// on two cores, discovery's heartbeats and their answers at 100 ms kept both cores busy and
/// discovery never completed; at 500 ms it does (docs/scale.md, "Discovery of a hundred
/// processes"). Smaller swarms keep Cyclone's timing: a reader that matches late gets a
/// transient-local sample (a Presence) a heartbeat later, which at 500 ms lets a vehicle's
/// first states arrive before its Presence has, and be refused as from an unknown writer.
inline constexpr std::size_t kSlowHeartbeatsBeyond = 64;
inline constexpr const char* kSlowHeartbeats =
    "<Internal><HeartbeatInterval min=\"100ms\" minsched=\"100ms\" max=\"8s\">500ms</HeartbeatInterval></Internal>";

/// This process's use of the machine over wall_s seconds, for the end-of-run log line: "cpu
/// X s (user + system) over W s wall = M ms per wall s; max rss R MB; context switches V
/// voluntary, I involuntary" (bench/swarm_bench.sh reads it).
std::string resources_text(double wall_s);

/// The run this process belongs to, for the rendezvous's rule of who is earlier: the wall
/// clock (ns) at which `skein run` started, which it gives its children in
/// SKEIN_RUN_STARTED_NS; 0 for a process started by hand (its own start then counts).
std::int64_t run_started_ns();

/// Lockstep is a throughput mode: this process and the threads it starts from now on
/// (Cyclone's among them, so call it before the first DDS entity) run under SCHED_BATCH,
/// which a woken thread does not preempt. A lockstep step is a burst of sends, each of
/// which wakes a reader in another process; without it, those wake-ups preempt the sender
/// part-way through its burst (docs/performance.md). No privilege is needed.
/// SKEIN_LOCKSTEP_SCHED=normal keeps the default policy (for comparisons). Returns an
/// empty string, or a warning to log (the policy could not be set, or an unknown value).
std::string schedule_lockstep();

/// SIGINT/SIGTERM set a flag (checked by the loops); SIGPIPE is ignored.
void install_stop_handlers();
bool stop_requested();

/// "name: message" on stderr, with the wall-clock time; printf-style.
void set_log_name(const std::string& name);
void log(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace skein::process
