#include <fcntl.h>
#include <sys/file.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <set>

#include "skein/control/formation.hpp"
#include "skein/control/path.hpp"

#include "launch.hpp"
#include "recording.hpp"
#include "skein/config/loader.hpp"
#include "skein/dds/security.hpp"
#include "skein/dds/startup.hpp"
#include "skein/link/blackbox.hpp"
#include "skein/monitor/metrics.hpp"
#include "skein/process/process.hpp"

namespace fs = std::filesystem;
namespace sp = skein::process;

namespace skein::cli {
namespace {

constexpr int kMonitor = RunOptions::kKillMonitor;
constexpr int kRelay = RunOptions::kKillRelay;

/// Where a restarted vehicle comes back: 4 m above its slot at flight time t, in hover, so
/// that it joins by descending into its own (free) slot and crosses nobody's path.
Eigen::Vector3d rejoin_point(const skein::Scenario& sc, int id, double t) {
  const skein::PathReference path(sc.path);
  const skein::AltitudeProfile alt(sc.altitude);
  const skein::PathSample p = path.at(t);
  const Eigen::Vector3d L(p.p_W.x(), p.p_W.y(), alt.at(t).z_m);
  Eigen::Vector3d o = sc.schedule().offset(id, t);
  o.z() += 4.0;
  return skein::formation_point(L, p.tangent_W, o);
}

/// The restarted monitor's part and the first monitors' link rows, kept as they were:
/// OUT/monitor-<n>/ holds what monitor n recorded; OUT/link.csv is their link rows in order.
void keep_monitor_parts(const fs::path& out, int restarts) {
  const fs::path last = out / ("monitor-" + std::to_string(restarts + 1));
  fs::create_directories(last);
  for (const char* f : {"timeseries.csv", "link.csv", "summary.json", "summary.txt", "flight.mcap"})
    if (fs::exists(out / f)) fs::copy_file(out / f, last / f, fs::copy_options::overwrite_existing);
  // link.csv: each monitor's rows, a later monitor's from after the earlier one's last step.
  std::vector<std::string> rows;
  std::int64_t last_step = -1;
  for (int p = 1; p <= restarts + 1; ++p) {
    std::ifstream in(p <= restarts ? out / ("monitor-" + std::to_string(p)) / "link.csv" : out / "link.csv");
    std::string line;
    if (!std::getline(in, line)) continue;
    if (rows.empty()) rows.push_back(line);
    while (std::getline(in, line)) {
      if (in.eof()) break;  // not whole
      const auto c1 = line.find(','), c2 = line.find(',', c1 + 1);
      if (c1 == std::string::npos) continue;
      const std::int64_t step = std::stoll(line.substr(c1 + 1, c2 - c1 - 1));
      if (step <= last_step) continue;
      last_step = step;
      rows.push_back(line);
    }
  }
  if (rows.empty()) return;
  {
    std::ofstream w(out / "link.csv.tmp", std::ios::binary);
    for (const std::string& r : rows) w << r << '\n';
  }
  fs::rename(out / "link.csv.tmp", out / "link.csv");
}

/// The vehicles the command line kills on purpose (--kill ID@T) and does not start again
/// after (--restart ID@T', T' > T): the monitor reports their loss without counting it.
std::vector<int> intended_losses(const RunOptions& o) {
  std::vector<int> ids;
  for (const auto& [id, t] : o.kills) {
    if (id < 0) continue;  // the monitor, the relay
    const bool back = std::any_of(o.restarts.begin(), o.restarts.end(),
                                  [&, id = id, t = t](const auto& r) { return r.first == id && r.second > t; });
    if (!back && std::count(ids.begin(), ids.end(), id) == 0) ids.push_back(id);
  }
  return ids;
}

/// After a monitor was lost: the flight's record rebuilt from every vehicle's black box
/// (each holds every step it flew, exactly), judged whole; the monitors' own parts stay in
/// OUT/monitor-<n>/. Returns the exit status the rebuilt record gives, or -1 when a black
/// box could not be read (then the restarted monitor's record, with its gap, stands).
int rebuild_after_monitor_loss(const skein::Scenario& sc, const fs::path& out, int restarts, double lost_t_s,
                               const RunOptions& o, std::int64_t epoch_ns) {
  keep_monitor_parts(out, restarts);
  nlohmann::json restart = {{"kind", "monitor_restart"}, {"lost_t_s", lost_t_s}, {"restarts", restarts}};
  std::ifstream in(out / "summary.json");
  nlohmann::json monitor_summary = nlohmann::json::parse(in, nullptr, false);
  in.close();
  if (!monitor_summary.is_discarded()) restart["resumed_from_step"] = monitor_summary["link"].value("resumed_from_step", 0);
  skein::BlackBoxFlight flight;
  try {
    for (const auto& v : sc.vehicles) {
      const fs::path box = out / "blackbox" / ("vehicle-" + std::to_string(v.id) + ".csv");
      std::ifstream f(box);
      if (!f) throw std::runtime_error("cannot read " + box.string());
      skein::read_black_box(f, box.string(), &flight);
    }
  } catch (const std::exception& e) {
    sp::log("warning: %s: the record keeps the monitor's gap", e.what());
    if (!monitor_summary.is_discarded()) {
      restart["rebuilt_from_black_boxes"] = false;
      monitor_summary["faults"].push_back(restart);
      std::ofstream(out / "summary.json") << monitor_summary.dump(2) << '\n';
    }
    return -1;
  }
  monitor::Summary s;
  // flight.mcap too, of the black boxes' states (they keep no references).
  std::optional<McapRecording> mcap;
  if (o.mcap) mcap.emplace((out / "flight.mcap.tmp").string(), sc, epoch_ns, mcap::parse_compression(o.mcap_compression));
  {
    std::ofstream csv(out / "timeseries.csv.tmp", std::ios::binary);
    monitor::FlightRecorder recorder(sc, &csv, intended_losses(o));
    static const std::vector<skein::VehicleStateMsg> kNone;
    static const std::vector<skein::FormationRefMsg> kNoReferences;
    static const std::vector<skein::LeaderTrajectoryMsg> kNoTrajectories;
    for (std::int64_t k = 0; k <= sc.steps(); ++k) {
      const auto it = flight.by_step.find(k);
      const auto& states = it == flight.by_step.end() ? kNone : it->second;
      const monitor::RowSummary rs = recorder.add(k, states);
      if (mcap) mcap->step(skein::sim::StepRecord{k, states, kNoReferences, kNoTrajectories, rs, recorder.judged()});
    }
    s = recorder.finish();
  }
  fs::rename(out / "timeseries.csv.tmp", out / "timeseries.csv");
  if (!monitor_summary.is_discarded()) {
    s.link = monitor_summary["link"];
    if (monitor_summary.value("outcome", "") == "stopped") {  // a stopped flight stays stopped
      s.outcome = "stopped";
      s.pass = false;
    }
  }
  restart["rebuilt_from_black_boxes"] = true;
  restart["black_box_records"] = flight.records;
  nlohmann::json j = s.to_json();
  j["faults"].push_back(restart);
  std::ofstream(out / "summary.json") << j.dump(2) << '\n';
  if (mcap) {
    try {
      mcap->finish(read_text(o.scenario), j);
      fs::rename(out / "flight.mcap.tmp", out / "flight.mcap");
    } catch (const std::exception& e) {
      sp::log("warning: %s: flight.mcap stays the restarted monitor's", e.what());
    }
  }
  std::ostringstream note;
  note << "  monitor lost at t = " << lost_t_s << " s and restarted; the record is rebuilt from the vehicles' black boxes ("
       << flight.records << " records); each monitor's own part is in " << (out / "monitor-<n>").string() << "\n";
  std::ofstream(out / "summary.txt") << s.to_text() << note.str();
  return s.pass ? sp::kExitPass : sp::kExitFail;
}

std::int64_t wall_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

/// The mission's epoch as an agent logged it ("mission: step 0 at epoch N ns"), 0 before.
std::int64_t mission_epoch(const fs::path& log) {
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find("step 0 at epoch ");
    if (at != std::string::npos) return std::stoll(line.substr(at + 16));
  }
  return 0;
}


void print_tail(const fs::path& log, int lines) {
  std::ifstream in(log);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) all.push_back(l);
  for (size_t i = all.size() > static_cast<size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i)
    std::cerr << "    " << all[i] << "\n";
}

/// Why the swarm refused a run: the first refusal or busy-domain line of its processes'
/// logs, without its time and program prefix.
std::string refusal_reason(const fs::path& logs) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(logs, ec)) {
    std::ifstream in(e.path());
    for (std::string l; std::getline(in, l);) {
      if (l.find("refused:") == std::string::npos && l.find("is busy") == std::string::npos) continue;
      std::string why = l.substr(l.find(": ") == std::string::npos ? 0 : l.find(": ") + 2);
      for (const char* said : {"refused: ", "error: "})  // REFUSED says it already
        if (why.rfind(said, 0) == 0) why = why.substr(std::strlen(said));
      return why;
    }
  }
  return "a process was refused by the swarm (see " + logs.string() + ")";
}

/// summary.json says skein run made the run (the monitor's own provenance kept beside).
void record_provenance(const fs::path& out, const RunOptions& o) {
  std::ifstream in(out / "summary.json");
  nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  in.close();
  if (s.is_discarded() || o.made_by.is_null()) return;
  nlohmann::json run = o.made_by;
  run["mode"] = o.mode;
  run["speed"] = o.speed;
  run["domain"] = o.domain;
  if (s.contains("run")) run["monitor"] = s["run"];
  s["run"] = run;
  std::ofstream(out / "summary.json") << s.dump(2) << '\n';
}

/// summary.json's traffic, and its line in summary.txt: what the vehicles' processes sent,
/// summed from their files in OUT/traffic/ (metrics.hpp traffic_json).
void record_traffic(const fs::path& out) {
  const nlohmann::json traffic = monitor::read_traffic(out.string());
  std::ifstream in(out / "summary.json");
  nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  in.close();
  if (s.is_discarded() || traffic.is_null()) return;
  s["traffic"] = traffic;
  std::ofstream(out / "summary.json") << s.dump(2) << '\n';
  std::ofstream(out / "summary.txt", std::ios::app) << monitor::traffic_text(traffic);
}

/// A run an agent refused (exit 2): its summary says REFUSED, not the STOPPED of the
/// monitor that was told to stop, nor a verdict on a flight that was not flown as specified.
void label_refused(const fs::path& out) {
  std::ifstream in(out / "summary.json");
  nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  in.close();
  if (s.is_discarded()) return;
  s["outcome"] = "refused";
  s["pass"] = false;
  std::ofstream(out / "summary.json") << s.dump(2) << '\n';
  std::ifstream t(out / "summary.txt");
  std::stringstream text;
  text << t.rdbuf();
  t.close();
  std::string body = text.str();
  const auto colon = body.find(": ");
  const auto paren = body.find(" (");
  if (colon != std::string::npos && paren != std::string::npos && colon < paren)
    body.replace(colon + 2, paren - colon - 2, "REFUSED");
  std::ofstream(out / "summary.txt") << body;
}

}  // namespace

pid_t spawn(const std::vector<std::string>& argv, const std::filesystem::path& log, int* stderr_pipe) {
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + log.string() + ": " + std::strerror(errno));
  int p[2] = {-1, -1};
  if (stderr_pipe && pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // The child dies with the launcher, however the launcher ends.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(sp::kExitError);
    dup2(fd, STDOUT_FILENO);
    dup2(stderr_pipe ? p[1] : fd, STDERR_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    std::fprintf(stderr, "cannot execute %s: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  close(fd);
  if (stderr_pipe) {
    close(p[1]);
    *stderr_pipe = p[0];
  }
  return pid;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
  return "ended";
}

std::string outputs_line(const fs::path& out) {
  std::string listed;
  for (const char* f : {"timeseries.csv", "link.csv", "summary.json", "summary.txt", "flight.mcap", "logs/", "blackbox/",
                        "traffic/"})
    if (fs::exists(out / f)) listed += (listed.empty() ? "" : ", ") + std::string(f);
  return "outputs: " + out.string() + "/ (" + listed + ")";
}

std::string prepare_output(const std::string& out, bool force) {
  std::error_code ec;
  const fs::path dir(out);
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    return ec ? "cannot create the output folder " + out + ": " + ec.message() : "";
  }
  if (!fs::is_directory(dir, ec)) return "the output path " + out + " exists and is not a folder";
  if (fs::is_empty(dir, ec)) return "";
  bool run_folder = false;
  for (const char* f : {"summary.json", "timeseries.csv", "logs", "blackbox", "traffic", "sweep.csv", "rows"})
    run_folder |= fs::exists(dir / f, ec);
  if (!force)
    return "the output folder " + out + " is not empty (a previous run or sweep?): pass --force to clear it, or choose "
           "another --out";
  if (!run_folder)
    return "the output folder " + out + " is not empty and does not look like a skein run or sweep folder: not cleared";
  for (const auto& e : fs::directory_iterator(dir, ec)) fs::remove_all(e.path(), ec);
  return ec ? "cannot clear " + out + ": " + ec.message() : "";
}

namespace {

/// A fault at its flight time (realtime): the scenario's `faults:` and --kill (SIGKILL),
/// --restart (the agent started again, rejoining).
struct Timed {
  int id;
  double t_s;
  bool restart;
  bool done = false;
};

/// Everything checked and chosen before a process starts: the faults, every process's
/// credentials, the output folder, the DDS domain. The exit status when the run cannot start.
std::optional<int> prepare(RunOptions& o, const skein::Scenario& sc, std::vector<Timed>* faults) {
  // The faults, checked before anything starts.
  std::vector<Timed>& due = *faults;
  for (const auto& f : sc.faults) due.push_back(Timed{f.vehicle, f.t_s, false});
  for (const auto& k : o.kills) due.push_back(Timed{k.first, k.second, false});
  for (const auto& r : o.restarts) due.push_back(Timed{r.first, r.second, true});
  if (!due.empty() && o.mode != "realtime") {
    std::fprintf(stderr, "error: losing or restarting a vehicle needs --mode realtime: in lockstep the others wait "
                         "for it (skein sim flies the scenario's faults deterministically)\n");
    return sp::kExitBadInput;
  }
  if (const std::string e = skein::dds::relay_refusal(sc); o.relay && !e.empty()) {
    std::fprintf(stderr, "error: --relay with %s\n", e.c_str());
    return sp::kExitBadInput;
  }
  for (const Timed& d : due) {
    bool known = (d.id == kMonitor || (d.id == kRelay && o.relay)) && !d.restart;
    for (const auto& v : sc.vehicles) known |= v.id == d.id;
    if (d.id == kRelay && !known) {
      std::fprintf(stderr, "error: --kill relay@%g: there is a relay only with --relay\n", d.t_s);
      return sp::kExitBadInput;
    }
    if (!known) {
      std::fprintf(stderr, "error: --%s %d@%g: the scenario has no vehicle %d\n", d.restart ? "restart" : "kill", d.id,
                   d.t_s, d.id);
      return sp::kExitBadInput;
    }
    if (!(d.t_s >= 0.0 && d.t_s < sc.duration_s)) {  // it would never happen
      std::fprintf(stderr, "error: --%s %d@%g: %g s is outside the flight, [0, %g) s\n", d.restart ? "restart" : "kill",
                   d.id, d.t_s, d.t_s, sc.duration_s);
      return sp::kExitBadInput;
    }
  }
  if (o.multicast)
    if (const std::string e = sp::multicast_refusal(); !e.empty()) {
      std::fprintf(stderr, "error: %s\n", e.c_str());
      return sp::kExitBadInput;
    }
  if (o.http_port > 0)
    if (const std::string e = sp::tcp_port_refusal(o.http_port); !e.empty()) {
      std::fprintf(stderr, "error: --http %d: %s\n", o.http_port, e.c_str());
      return sp::kExitBadInput;
    }
  if (!o.security.empty())  // every process's credentials, before anything starts
    for (const dds::Grant& g : dds::grants_for(sc)) {
      dds::Credentials c;
      if (const std::string e = dds::load_credentials(o.security, g.name, &c, sc.name); !e.empty()) {
        std::fprintf(stderr, "error: --secure: %s\n", e.c_str());
        return sp::kExitBadInput;
      }
    }
  if (o.out.empty()) o.out = "runs/" + sc.name;
  if (const std::string e = prepare_output(o.out, o.force); !e.empty()) {
    std::fprintf(stderr, "error: %s\n", e.c_str());
    return sp::kExitBadInput;
  }
  // One swarm per domain: without --domain, the first of 0..9 that no other skein run on
  // this machine holds (a lock file in /tmp, held for the run; the suites use 10 and up).
  if (o.domain < 0) {
    for (int d = 0; d < 10 && o.domain < 0; ++d) {
      const int fd = open(("/tmp/skein-domain-" + std::to_string(d) + ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd >= 0 && flock(fd, LOCK_EX | LOCK_NB) == 0)
        o.domain = d;  // the descriptor stays open, and the lock held, until this process ends
      else if (fd >= 0)
        close(fd);
    }
    if (o.domain < 0) {
      std::fprintf(stderr, "error: DDS domains 0-9 are all held by other skein runs on this machine; pass --domain\n");
      return sp::kExitBadInput;
    }
    if (!o.quiet) sp::log("DDS domain %d (the first free of 0-9; --domain chooses another)", o.domain);
  }
  return std::nullopt;
}

/// One distributed run under way: the processes it started and what became of them.
class Launcher {
 public:
  Launcher(const RunOptions& options, const skein::Scenario& scenario, std::vector<Timed> faults)
      : o(options), sc(scenario), due(std::move(faults)), out(options.out), logs(out / "logs") {}
  int run();

 private:
  pid_t start_monitor(bool resume);
  void start_relay();
  void start_agents();
  /// A process of the run ended with status: restart a lost monitor, or judge the end.
  void on_exit(pid_t pid, int status);
  /// The faults due by now (their flight time on the mission's clock).
  void apply_faults();
  void terminate_all(int sig) {
    for (const auto& [pid, name] : alive) kill(pid, sig);
  }
  /// What it leaves: the record rebuilt after a lost monitor, the labels, the provenance,
  /// the summary printed, the figures; its exit status.
  int finish();

  const RunOptions& o;
  const skein::Scenario& sc;
  std::vector<Timed> due;
  const fs::path out, logs;
  std::string bin, speed, domain, timeout;
  std::map<pid_t, std::string> alive;  // pid -> name
  std::vector<std::thread> tees;       // the monitors' stderr to the terminal and their logs
  pid_t monitor = -1;
  pid_t relay = -1;
  int restarts = 0;
  double monitor_lost_t = -1.0;
  std::map<int, pid_t> pid_of;
  std::map<int, std::vector<std::string>> agent_args;
  std::int64_t epoch_ns = 0;  // step 0 on the wall clock, from an agent's log
  int monitor_status = -1;
  bool failed = false, refused = false, forwarded = false, tty = false;
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

pid_t Launcher::start_monitor(bool resume) {
  int err = -1;
  std::vector<std::string> args = {bin + "/skein-monitor", "--scenario", o.scenario, "--mode", o.mode, "--out", o.out,
                                   "--domain", domain, "--presence-timeout", std::to_string(o.presence_timeout_s + 10)};
  if (resume) args.insert(args.end(), {"--resume", "--force"});  // the first one's files were moved aside
  if (tty) args.push_back("--live");  // its line, redrawn, on this terminal (teed below)
  if (o.http_port > 0) args.insert(args.end(), {"--http", "127.0.0.1:" + std::to_string(o.http_port)});
  if (!o.security.empty()) args.insert(args.end(), {"--security", o.security});
  if (!o.mcap) args.push_back("--no-mcap");
  if (o.mcap) args.insert(args.end(), {"--mcap-compression", o.mcap_compression});
  if (o.multicast) args.push_back("--multicast");
  if (const std::vector<int> ids = intended_losses(o); !ids.empty()) {
    std::string list;
    for (int id : ids) list += (list.empty() ? "" : ",") + std::to_string(id);
    args.insert(args.end(), {"--intended-losses", list});
  }
  const pid_t pid = spawn(args, logs / "monitor.log", &err);
  alive[pid] = "monitor";
  tees.emplace_back([&, err] {
    std::ofstream log(logs / "monitor.log", std::ios::app);
    char buf[4096];
    for (ssize_t n; (n = read(err, buf, sizeof buf)) > 0;) {
      log.write(buf, n);
      log.flush();
      if (!o.quiet) (void)!write(STDERR_FILENO, buf, static_cast<size_t>(n));
    }
    close(err);
  });
  return pid;
}

void Launcher::start_relay() {
  std::vector<std::string> args = {bin + "/skein-relay", "--scenario", o.scenario, "--mode", o.mode, "--domain", domain,
                                   "--presence-timeout", timeout};
  if (o.quiet) args.push_back("-q");
  if (o.multicast) args.push_back("--multicast");
  relay = spawn(args, logs / "relay.log", nullptr);
  alive[relay] = "relay";
}

void Launcher::start_agents() {
for (std::size_t rank = 0; rank < sc.vehicles.size(); ++rank) {
  const skein::VehicleSpec& v = sc.vehicles[rank];
  const std::string id = std::to_string(v.id);
  std::vector<std::string> args = {bin + "/skein-agent", "--scenario", o.scenario, "--id", id, "--mode", o.mode,
                                   "--speed", speed, "--domain", domain, "--presence-timeout", timeout,
                                   "--wait-monitors", "1", "--out", out.string()};
  if (!o.security.empty()) args.insert(args.end(), {"--security", o.security});
  if (o.relay) args.push_back("--relay");
  if (o.multicast) args.push_back("--multicast");
  if (o.spread > 0) {
    char phase[32];
    std::snprintf(phase, sizeof phase, "%.6f", o.spread * static_cast<double>(rank) / static_cast<double>(sc.vehicles.size()));
    args.insert(args.end(), {"--phase", phase});
  }
  const pid_t pid = spawn(args, logs / ("agent-" + id + ".log"), nullptr);
  alive[pid] = "agent " + id;
  pid_of[v.id] = pid;
  agent_args[v.id] = args;
}
}

void Launcher::on_exit(pid_t pid, int status) {
  const std::string name = alive[pid];
  alive.erase(pid);
  if (pid == monitor && WIFSIGNALED(status) && o.mode == "realtime" && !forwarded && alive.size() > 0) {
    // The monitor is an observer: the swarm flies on, and a new monitor takes over the
    // recording. The first one's rows (whole rows) are kept; at the end the record is
    // rebuilt from the vehicles' black boxes.
    ++restarts;
    const fs::path part = out / ("monitor-" + std::to_string(restarts));
    fs::create_directories(part);
    for (const char* f : {"timeseries.csv", "link.csv", "flight.mcap"})
      if (fs::exists(out / f)) fs::rename(out / f, part / f);
    if (epoch_ns == 0) epoch_ns = mission_epoch(logs / ("agent-" + std::to_string(sc.vehicles.front().id) + ".log"));
    monitor_lost_t = epoch_ns ? static_cast<double>(wall_ns() - epoch_ns) * 1e-9 * o.speed : 0.0;
    sp::log("the monitor %s at t = %.2f s of flight: the swarm flies on; a new monitor records from now "
            "(the first one's rows are in %s; the record is rebuilt from the black boxes at the end)", describe_status(status).c_str(), monitor_lost_t, part.c_str());
    monitor = start_monitor(true);
    return;
  }
  if (pid == monitor) {
    monitor_status = status;
    // The flight is over for the record; agents still flying are told to stop.
    if (!alive.empty() && deadline == std::chrono::steady_clock::time_point::max())
      deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  } else if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0) && !forwarded) {
    sp::log("%s %s", name.c_str(), describe_status(status).c_str());
    print_tail(logs / (name == "relay" ? "relay.log" : "agent-" + name.substr(6) + ".log"), 3);
    // An agent refused or failed: the swarm cannot fly as specified. (One killed by a
    // signal is a fault the others ride out; the monitor reports it.)
    if (WIFEXITED(status)) {
      failed = true;
      refused |= WEXITSTATUS(status) == sp::kExitBadInput;
      terminate_all(SIGTERM);
      forwarded = true;
      deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    }
  }
}

void Launcher::apply_faults() {
  if (!due.empty() && epoch_ns == 0) epoch_ns = mission_epoch(logs / ("agent-" + std::to_string(sc.vehicles.front().id) + ".log"));
  const double flight_s = epoch_ns ? static_cast<double>(wall_ns() - epoch_ns) * 1e-9 * o.speed : -1.0;
  for (Timed& d : due) {
    if (d.done || epoch_ns == 0 || flight_s < d.t_s) continue;
    d.done = true;
    const auto it = pid_of.find(d.id);
    const pid_t running = d.id == kMonitor ? monitor
                          : d.id == kRelay ? (alive.count(relay) ? relay : 0)
                          : it != pid_of.end() && alive.count(it->second) ? it->second : 0;
    if (!d.restart) {
      if (running <= 0) continue;
      kill(running, SIGKILL);
      if (o.quiet) continue;
      if (d.id == kMonitor) sp::log("fault: killed the monitor (SIGKILL) at t = %.2f s of flight", flight_s);
      else if (d.id == kRelay) sp::log("fault: killed the relay (SIGKILL) at t = %.2f s of flight", flight_s);
      else sp::log("fault: killed agent %d (SIGKILL) at t = %.2f s of flight", d.id, flight_s);
      continue;
    }
    if (running > 0) {
      sp::log("--restart %d@%g: agent %d is still flying; not restarted", d.id, d.t_s, d.id);
      continue;
    }
    // A replacement vehicle: 4 m above its slot of now, in hover, joining the flight.
    const Eigen::Vector3d at = rejoin_point(sc, d.id, flight_s);
    std::vector<std::string> args = agent_args.at(d.id);
    char from[96];
    std::snprintf(from, sizeof from, "%.3f,%.3f,%.3f", at.x(), at.y(), at.z());
    args.insert(args.end(), {"--rejoin", "--from", from});
    const pid_t again = spawn(args, logs / ("agent-" + std::to_string(d.id) + ".log"), nullptr);
    alive[again] = "agent " + std::to_string(d.id);
    pid_of[d.id] = again;
    if (!o.quiet) sp::log("fault: restarted agent %d at t = %.2f s of flight, from (%s)", d.id, flight_s, from);
  }
}

int Launcher::run() {
  fs::create_directories(logs);
  sp::use_default_dds_config(sc.vehicles.size(), o.multicast);  // children inherit CYCLONEDDS_URI
  sp::set_log_name("skein run");
  sp::install_stop_handlers();
  tty = isatty(STDERR_FILENO) && !o.quiet;
  bin = sp::executable_dir();
  char speed_buf[32];
  std::snprintf(speed_buf, sizeof speed_buf, "%.15g", o.speed);
  speed = speed_buf;
  domain = std::to_string(o.domain);
  timeout = std::to_string(o.presence_timeout_s);

  monitor = start_monitor(false);
  if (o.relay) start_relay();
  start_agents();
  if (!o.quiet)
    sp::log("%zu agents%s and a monitor started (%s mode%s, domain %d); logs in %s", sc.vehicles.size(),
            o.relay ? ", a relay" : "", o.mode.c_str(), o.mode == "realtime" ? (", speed " + speed).c_str() : "", o.domain, logs.c_str());
  while (!alive.empty()) {
    if (sp::stop_requested() && !forwarded) {
      sp::log("stopping: forwarding SIGTERM to every process");
      terminate_all(SIGTERM);
      forwarded = true;
      deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && alive.count(pid)) {
      on_exit(pid, status);
      continue;
    }
    apply_faults();
    if (std::chrono::steady_clock::now() > deadline) {
      sp::log("processes still running after the grace time: killing them");
      terminate_all(SIGKILL);
      deadline = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return finish();
}

int Launcher::finish() {
  for (std::thread& t : tees) t.join();
  int rebuilt = -1;
  if (restarts > 0) rebuilt = rebuild_after_monitor_loss(sc, out, restarts, monitor_lost_t, o, epoch_ns);
  // Refused by the swarm: an agent exited 2, or the monitor (a busy domain).
  refused |= WIFEXITED(monitor_status) && WEXITSTATUS(monitor_status) == sp::kExitBadInput;
  if (refused) label_refused(out);
  record_provenance(out, o);
  record_traffic(out);
  // A refusal is said even with -q: only why, no verdict on a flight that did not fly.
  if (refused) std::cout << sc.name << ": REFUSED: " << refusal_reason(logs) << "\n";
  if (!o.quiet) {
    if (!refused) {
      std::ifstream s(out / "summary.txt");
      if (s) std::cout << s.rdbuf();
    }
    std::cout << outputs_line(out) << "\n";
  }
  if (o.plot && fs::exists(out / "timeseries.csv")) plot_run(o.out, o.quiet);
  if (failed) return refused ? sp::kExitBadInput : sp::kExitError;
  if (sp::stop_requested()) return sp::kExitInterrupted;
  if (rebuilt >= 0) return rebuilt;
  if (WIFEXITED(monitor_status)) return WEXITSTATUS(monitor_status);
  return sp::kExitError;
}

}  // namespace

int run_swarm(RunOptions o) {
  const std::int64_t started_ns = wall_ns();
  const std::optional<skein::Scenario> loaded = load_or_report(o.scenario);
  if (!loaded) return sp::kExitBadInput;
  std::vector<Timed> due;
  if (const std::optional<int> rc = prepare(o, *loaded, &due)) return *rc;
  // Children inherit it: of two runs started at once on one domain, the earlier flies whole.
  setenv("SKEIN_RUN_STARTED_NS", std::to_string(started_ns).c_str(), 1);
  return Launcher(o, *loaded, std::move(due)).run();
}

}  // namespace skein::cli
