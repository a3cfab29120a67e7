#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>
#include <vector>

#include "launch.hpp"
#include "skein/config/loader.hpp"
#include "skein/process/process.hpp"

namespace fs = std::filesystem;
namespace sp = skein::process;

namespace skein::cli {
namespace {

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

/// fork + exec with stdout/stderr into log (and stderr to the terminal too when tee_fd >= 0
/// is given: the child's stderr then goes into a pipe read by the launcher).
pid_t spawn(const std::vector<std::string>& argv, const fs::path& log, int* stderr_pipe) {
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

void print_tail(const fs::path& log, int lines) {
  std::ifstream in(log);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) all.push_back(l);
  for (size_t i = all.size() > static_cast<size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i)
    std::cerr << "    " << all[i] << "\n";
}

}  // namespace

int run_swarm(RunOptions o) {
  agent::Scenario sc;
  try {
    sc = config::load_scenario(o.scenario);
  } catch (const config::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return sp::kExitBadInput;
  }
  // Faults: the scenario's `faults:` and --kill, SIGKILL at their flight time (realtime).
  struct Kill {
    int id;
    double t_s;
    bool done = false;
  };
  std::vector<Kill> kills;
  for (const auto& f : sc.faults) kills.push_back(Kill{f.vehicle, f.t_s});
  for (const auto& k : o.kills) kills.push_back(Kill{k.first, k.second});
  if (!kills.empty() && o.mode != "realtime") {
    std::fprintf(stderr, "error: losing a vehicle needs --mode realtime: in lockstep the others wait for it "
                         "(skein sim flies the scenario's faults deterministically)\n");
    return sp::kExitBadInput;
  }
  for (const Kill& k : kills) {
    bool known = false;
    for (const auto& v : sc.vehicles) known |= v.id == k.id;
    if (!known) {
      std::fprintf(stderr, "error: --kill %d@%g: the scenario has no vehicle %d\n", k.id, k.t_s, k.id);
      return sp::kExitBadInput;
    }
  }
  if (o.out.empty()) o.out = "runs/" + sc.name;
  const fs::path out(o.out), logs = out / "logs";
  fs::create_directories(logs);
  sp::use_default_dds_config();  // children inherit CYCLONEDDS_URI
  sp::set_log_name("skein run");
  sp::install_stop_handlers();
  const bool tty = isatty(STDERR_FILENO) && !o.quiet;
  const std::string bin = sp::executable_dir();
  char speed_buf[32];
  std::snprintf(speed_buf, sizeof speed_buf, "%.15g", o.speed);
  const std::string speed = speed_buf, domain = std::to_string(o.domain),
                    timeout = std::to_string(o.presence_timeout_s);

  std::map<pid_t, std::string> alive;  // pid -> name
  int monitor_err = -1;
  const pid_t monitor =
      spawn({bin + "/skein-monitor", "--scenario", o.scenario, "--mode", o.mode, "--out", o.out, "--domain",
             domain, "--presence-timeout", std::to_string(o.presence_timeout_s + 10)},
            logs / "monitor.log", &monitor_err);
  alive[monitor] = "monitor";
  // The monitor's stderr (progress line, silence reports) goes to the terminal and its log.
  std::thread tee([&] {
    std::ofstream log(logs / "monitor.log", std::ios::app);
    char buf[4096];
    for (ssize_t n; (n = read(monitor_err, buf, sizeof buf)) > 0;) {
      log.write(buf, n);
      log.flush();
      if (tty) (void)!write(STDERR_FILENO, buf, static_cast<size_t>(n));
    }
    close(monitor_err);
  });
  std::map<int, pid_t> pid_of;
  for (const auto& v : sc.vehicles) {
    const std::string id = std::to_string(v.id);
    std::vector<std::string> args = {bin + "/skein-agent", "--scenario", o.scenario, "--id", id, "--mode", o.mode,
                                     "--speed", speed, "--domain", domain, "--presence-timeout", timeout,
                                     "--wait-monitors", "1"};
    const pid_t pid = spawn(args, logs / ("agent-" + id + ".log"), nullptr);
    alive[pid] = "agent " + id;
    pid_of[v.id] = pid;
  }
  std::int64_t epoch_ns = 0;  // step 0 on the wall clock, from an agent's log
  if (!o.quiet)
    sp::log("%zu agents and a monitor started (%s mode%s, domain %d); logs in %s", sc.vehicles.size(),
            o.mode.c_str(), o.mode == "realtime" ? (", speed " + speed).c_str() : "", o.domain, logs.c_str());

  int monitor_status = -1;
  bool failed = false, forwarded = false;
  auto terminate_all = [&](int sig) {
    for (const auto& [pid, name] : alive) kill(pid, sig);
  };
  auto deadline = std::chrono::steady_clock::time_point::max();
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
      const std::string name = alive[pid];
      alive.erase(pid);
      if (pid == monitor) {
        monitor_status = status;
        // The flight is over for the record; agents still flying are told to stop.
        if (!alive.empty() && deadline == std::chrono::steady_clock::time_point::max())
          deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      } else if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0) && !forwarded) {
        sp::log("%s %s", name.c_str(), describe_status(status).c_str());
        print_tail(logs / ("agent-" + name.substr(6) + ".log"), 3);
        // An agent refused or failed: the swarm cannot fly as specified. (One killed by a
        // signal is a fault the others ride out; the monitor reports it.)
        if (WIFEXITED(status)) {
          failed = true;
          terminate_all(SIGTERM);
          forwarded = true;
          deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
        }
      }
      continue;
    }
    if (!kills.empty()) {
      if (epoch_ns == 0) epoch_ns = mission_epoch(logs / ("agent-" + std::to_string(sc.vehicles.front().id) + ".log"));
      if (epoch_ns != 0) {
        const double flight_s = static_cast<double>(wall_ns() - epoch_ns) * 1e-9 * o.speed;
        for (Kill& k : kills)
          if (!k.done && flight_s >= k.t_s) {
            k.done = true;
            const auto it = pid_of.find(k.id);
            if (it != pid_of.end() && alive.count(it->second)) {
              kill(it->second, SIGKILL);
              if (!o.quiet) sp::log("fault: killed agent %d (SIGKILL) at t = %.2f s of flight", k.id, flight_s);
            }
          }
      }
    }
    if (std::chrono::steady_clock::now() > deadline) {
      sp::log("processes still running after the grace time: killing them");
      terminate_all(SIGKILL);
      deadline = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  tee.join();
  if (!o.quiet) {
    std::ifstream s(out / "summary.txt");
    if (s) std::cout << s.rdbuf();
    std::cout << "outputs: " << out.string() << "/ (timeseries.csv, link.csv, summary.json, logs/)\n";
  }
  if (o.plot && fs::exists(out / "timeseries.csv")) plot_run(o.out, o.quiet);
  if (failed) return sp::kExitError;
  if (sp::stop_requested()) return sp::kExitInterrupted;
  if (WIFEXITED(monitor_status)) return WEXITSTATUS(monitor_status);
  return sp::kExitError;
}

}  // namespace skein::cli
