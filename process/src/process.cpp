#include "skein/process/process.hpp"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/resource.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace skein::process {
namespace {
volatile std::sig_atomic_t g_stop = 0;
std::string g_name = "skein";
void on_signal(int) { g_stop = 1; }
}  // namespace

ReadyFile::~ReadyFile() {
  if (made_) std::remove(path_.c_str());
}

std::string ReadyFile::mark() {
  if (path_.empty() || made_) return "";
  const std::string tmp = path_ + ".tmp";
  {
    std::ofstream f(tmp);
    f << getpid() << '\n';
    if (!f) return "cannot write " + tmp;
  }
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) return "cannot rename " + tmp + " to " + path_;
  made_ = true;
  return "";
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

std::string executable_dir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  const std::string p(buf, static_cast<size_t>(n));
  return p.substr(0, p.find_last_of('/'));
}

std::string resources_text(double wall_s) {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "cpu %.3f s (user + system) over %.3f s wall = %.1f ms per wall s; max rss %.1f MB; "
                "context switches %ld voluntary, %ld involuntary",
                cpu_s, wall_s, 1e3 * cpu_s / (wall_s > 1e-9 ? wall_s : 1e-9), static_cast<double>(ru.ru_maxrss) / 1024.0,
                ru.ru_nvcsw, ru.ru_nivcsw);
  return buf;
}

std::int64_t run_started_ns() {
  const char* v = std::getenv("SKEIN_RUN_STARTED_NS");
  if (!v || !*v) return 0;
  char* end = nullptr;
  const long long ns = std::strtoll(v, &end, 10);
  return *end == '\0' && ns > 0 ? ns : 0;
}

namespace {
// The shipped configurations' file names, beside the executables and in the source tree.
const std::string kUnicastFile = "/cyclonedds-loopback.xml", kMulticastFile = "/cyclonedds-loopback-multicast.xml";

std::string shipped_dds_uri(std::size_t vehicles, bool multicast) {
  const std::string name = (multicast ? kMulticastFile : kUnicastFile).substr(1);
  std::string path = executable_dir() + "/" + name;
  if (!std::ifstream(path).good()) path = (std::filesystem::path(SKEIN_DEFAULT_DDS_CONFIG).parent_path() / name).string();
  return "file://" + path + (vehicles > kSlowHeartbeatsBeyond ? std::string(",") + kSlowHeartbeats : "");
}
}  // namespace

std::string use_default_dds_config(std::size_t vehicles, bool multicast) {
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri && *uri) {
    // The shipped loopback configuration named (by a test, a launcher) is swapped for its
    // multicast twin beside it; any other is the user's, used as it is.
    std::string u = uri;
    if (const auto at = u.find(kUnicastFile); multicast && at != std::string::npos) {
      u.replace(at, kUnicastFile.size(), kMulticastFile);
      setenv("CYCLONEDDS_URI", u.c_str(), 1);
    }
    return u;
  }
  const std::string uri = shipped_dds_uri(vehicles, multicast);
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  return uri;
}

bool delivers_by_multicast(const std::string& uri) { return uri.find(kMulticastFile) != std::string::npos; }

std::string multicast_refusal() {
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri && *uri) {
    const std::string u = uri;
    if (u.find(kMulticastFile) == std::string::npos && u.find(kUnicastFile) == std::string::npos)
      return "--multicast flies with the shipped cyclonedds-loopback-multicast.xml, but CYCLONEDDS_URI names another "
             "configuration (" + u + "): allow multicast in it and leave out --multicast, or unset CYCLONEDDS_URI";
  }
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, "lo", IFNAMSIZ - 1);
  const bool ok = fd >= 0 && ioctl(fd, SIOCGIFFLAGS, &ifr) == 0;
  const int err = errno;
  if (fd >= 0) close(fd);
  if (!ok) return std::string("--multicast: cannot read the flags of lo: ") + std::strerror(err);
  if (!(ifr.ifr_flags & IFF_UP)) return "--multicast: lo is down (ip link set lo up)";
  if (!(ifr.ifr_flags & IFF_MULTICAST))
    return "--multicast: lo does not carry multicast in this network namespace; fly inside a namespace of your own "
           "where it does (ip netns add NS; ip -n NS link set lo up; ip -n NS link set lo multicast on; "
           "ip netns exec NS skein run ... --multicast), or without --multicast (unicast)";
  return {};
}

std::string tcp_port_refusal(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::string("cannot make a socket: ") + std::strerror(errno);
  int yes = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0 && listen(fd, 1) == 0;
  const int err = errno;
  close(fd);
  if (ok) return {};
  return "127.0.0.1:" + std::to_string(port) + " cannot be served: " + std::strerror(err) +
         (err == EADDRINUSE ? " (another program listens there; choose another port)" : "");
}

std::string schedule_lockstep() {
  const char* env = std::getenv("SKEIN_LOCKSTEP_SCHED");
  const std::string want = env && *env ? env : "batch";
  if (want == "normal") return {};
  if (want != "batch") return "SKEIN_LOCKSTEP_SCHED must be batch or normal, got '" + want + "'; keeping the default policy";
  const sched_param p{};  // SCHED_BATCH has the one static priority 0
  if (sched_setscheduler(0, SCHED_BATCH, &p) != 0) return std::string("SCHED_BATCH: ") + std::strerror(errno);
  return {};
}

void install_stop_handlers() {
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

bool stop_requested() { return g_stop != 0; }

void set_log_name(const std::string& name) { g_name = name; }

void log(const char* fmt, ...) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  tm t{};
  localtime_r(&ts.tv_sec, &t);
  // Whole, however long (a scenario refused with twenty errors is one message).
  char small[1024];
  va_list ap, again;
  va_start(ap, fmt);
  va_copy(again, ap);
  const int n = std::vsnprintf(small, sizeof small, fmt, ap);
  va_end(ap);
  std::string large;
  if (n >= static_cast<int>(sizeof small)) {
    large.resize(static_cast<size_t>(n) + 1);
    std::vsnprintf(large.data(), large.size(), fmt, again);
    large.resize(static_cast<size_t>(n));
  }
  va_end(again);
  std::fprintf(stderr, "%02d:%02d:%02d.%03ld %s: %s\n", t.tm_hour, t.tm_min, t.tm_sec,
               ts.tv_nsec / 1000000, g_name.c_str(), large.empty() ? small : large.c_str());
}

}  // namespace skein::process
