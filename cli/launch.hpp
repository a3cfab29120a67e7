// `skein run` and `skein plot`: the launcher of a distributed swarm on this host, and the
// figures of a run. Both are process shells; what they start does the work.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/process/process.hpp"
#include "skein/config/loader.hpp"

namespace skein::cli {

/// The scenario, or nullopt after printing "error: FILE:LINE:COL: key: what" (exit 2 then).
inline std::optional<skein::Scenario> load_or_report(const std::string& path) {
  try {
    return config::load_scenario(path);
  } catch (const config::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return std::nullopt;
  }
}

/// Makes `out` ready for a new run: created when missing, used when empty. A folder holding
/// something is refused unless force, which clears it, but only when it looks like a run or
/// sweep folder (summary.json, timeseries.csv, logs/, blackbox/, sweep.csv or rows/ in it):
/// --force never empties an arbitrary folder. Returns "" or what is wrong (exit 2 then).
std::string prepare_output(const std::string& out, bool force);

/// "outputs: DIR/ (timeseries.csv, ...)": what a run folder holds, as skein sim and skein run
/// print it.
std::string outputs_line(const std::filesystem::path& out);

/// A child's wait status in words: "exited with status 2", "killed by signal Killed".
std::string describe_status(int status);

using skein::process::read_text;

/// fork + exec of argv with stdout and stderr into log (stderr into a pipe instead, whose
/// read end is returned in *stderr_pipe, when that is given). The child gets
/// PR_SET_PDEATHSIG = SIGTERM: it never outlives the caller. Throws std::runtime_error.
pid_t spawn(const std::vector<std::string>& argv, const std::filesystem::path& log, int* stderr_pipe = nullptr);

struct RunOptions {
  std::string scenario;
  std::string out;         // default runs/<scenario name>
  std::string mode = "lockstep";
  double speed = 1.0;
  int domain = -1;         // -1: the first of 0..9 no other skein run on this machine holds
  double presence_timeout_s = 30.0;
  bool quiet = false;
  bool plot = false;       // run `skein plot` on the output afterwards
  bool force = false;      // clear an existing run folder at `out`
  bool mcap = true;        // the monitor writes flight.mcap
  std::string mcap_compression = "zstd";  // its chunks: zstd, lz4 or none
  bool relay = false;      // a skein-relay carries the states; the agents read its batches
  bool multicast = false;  // every process flies with the shipped multicast loopback configuration
  double spread = 0.0;     // realtime: the agents' step phases spread over this fraction of a period
  int http_port = 0;       // the monitor's live view on 127.0.0.1:PORT (0: none)
  std::string security;    // DDS Security key folder (skein keys): every process joins with its identity
  nlohmann::json made_by;  // provenance of the command (summary.json "run")
  static constexpr int kKillMonitor = -1, kKillRelay = -2;  // --kill monitor@T, relay@T
  std::vector<std::pair<int, double>> kills;  // --kill ID@T: SIGKILL agent ID (or the monitor, the relay) at flight time T
  std::vector<std::pair<int, double>> restarts;  // --restart ID@T: start agent ID again (--rejoin) at T
};

/// Spawns one skein-agent per vehicle and a skein-monitor, forwards SIGINT/SIGTERM, collects
/// their logs in OUT/logs, prints the monitor's summary and returns its exit status.
/// Children get PR_SET_PDEATHSIG, so none survives the launcher, even when it is killed.
int run_swarm(RunOptions o);

/// Writes PNG figures and index.html for a run folder (timeseries.csv, summary.json) with
/// gnuplot. Returns 0, 2 (no such run) or 3 (gnuplot failed).
/// with: another run folder whose closest-pair distance and trajectories are drawn beside.
int plot_run(const std::string& dir, bool quiet, const std::string& with = "");

}  // namespace skein::cli
