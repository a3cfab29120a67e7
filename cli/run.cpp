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
  for (const auto& v : sc.vehicles) {
    const std::string id = std::to_string(v.id);
    std::vector<std::string> args = {bin + "/skein-agent", "--scenario", o.scenario, "--id", id, "--mode", o.mode,
                                     "--speed", speed, "--domain", domain, "--presence-timeout", timeout,
                                     "--wait-monitors", "1"};
    alive[spawn(args, logs / ("agent-" + id + ".log"), nullptr)] = "agent " + id;
  }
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
