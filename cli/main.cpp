// skein: the command-line front end.
//   skein validate SCENARIO...     check scenario files, run nothing
//   skein schema                   every scenario key, its type and range
//   skein sim SCENARIO [--out DIR] run every vehicle in one process, deterministically
//   skein run SCENARIO [...]       one skein-agent process per vehicle + a skein-monitor
//   skein plot DIR                 figures and index.html for a run
//   skein sweep SCENARIO [...]     a grid of network impairments, in parallel processes
//   skein keys DIR --scenario F    DDS Security credentials for a swarm (--check: verify them)
// Exit status: 0 pass, 1 a pass criterion failed, 2 bad input (scenario, usage), 3 error,
// 130 interrupted.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <fstream>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "skein/config/loader.hpp"
#include "skein/mission/keys.hpp"
#include "launch.hpp"
#include "sweep.hpp"
#include "keys.hpp"
#include "skein/process/process.hpp"
#include "skein/process/shell.hpp"
#include "recording.hpp"
#include "skein/sim/sim.hpp"

namespace fs = std::filesystem;
namespace sp = skein::process;
using skein::process::kExitBadInput;
using skein::process::kExitError;
using skein::process::kExitFail;

namespace {

int cmd_validate(const std::vector<std::string>& files) {
  int status = 0;
  for (const auto& f : files) {
    try {
      const auto sc = skein::config::load_scenario(f);
      std::printf("%s: ok (%s, %zu vehicles, %g s; its data needs %.0f kbit/s of a shared link in steady flight, "
                  "%.0f by multicast)\n",
                  f.c_str(), sc.name.c_str(), sc.vehicles.size(), sc.duration_s, sc.data_kbit_per_s(false),
                  sc.data_kbit_per_s(true));
    } catch (const skein::config::ScenarioError& e) {
      std::cerr << "error: " << e.what() << "\n";
      status = kExitBadInput;
    }
  }
  return status;
}

struct SimOptions {
  std::string scenario, out;
  bool quiet = false, plot = false, force = false, mcap = true;
  std::string mcap_compression = "zstd";
  int threads = 0;  // 0: one per core
};

int cmd_sim(SimOptions o, nlohmann::json made_by) {
  const std::optional<skein::Scenario> loaded = skein::cli::load_or_report(o.scenario);
  if (!loaded) return kExitBadInput;
  const skein::Scenario& sc = *loaded;
  if (o.out.empty()) o.out = "runs/" + sc.name;
  if (const std::string e = skein::cli::prepare_output(o.out, o.force); !e.empty()) {
    std::cerr << "error: " << e << "\n";
    return kExitBadInput;
  }
  const fs::path csv_path = fs::path(o.out) / "timeseries.csv";
  std::ofstream csv(csv_path, std::ios::binary);
  if (!csv) {
    std::cerr << "error: cannot write " << csv_path << "\n";
    return kExitError;
  }
  std::optional<skein::cli::McapRecording> mcap;
  if (o.mcap)
    mcap.emplace((fs::path(o.out) / "flight.mcap").string(), sc, 0, skein::mcap::parse_compression(o.mcap_compression));
  const bool tty = isatty(STDERR_FILENO) && !o.quiet;
  auto progress = [&](std::int64_t k, std::int64_t n) {
    if (!tty) return;
    std::fprintf(stderr, "\r%s: %5.1f%% (t = %.1f s)", sc.name.c_str(), 100.0 * static_cast<double>(k) / static_cast<double>(n),
                 static_cast<double>(k) * sc.control_dt_s);
    if (k == n) std::fputc('\n', stderr);
  };
  skein::sim::Observer observe;
  if (mcap) observe = [&](const skein::sim::StepRecord& r) { mcap->step(r); };
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // SIGINT/SIGTERM end the flight at the step under way: what was flown is judged and
  // written whole, labelled STOPPED (exit 130), as skein run does.
  sp::install_stop_handlers();
  skein::monitor::Summary s = skein::sim::run(sc, &csv, progress, observe, threads, [] { return sp::stop_requested(); });
  const bool stopped = sp::stop_requested();
  if (stopped) {
    if (tty) std::fputc('\n', stderr);
    s.outcome = "stopped";
    s.pass = false;
  }
  made_by["mode"] = "sim";
  s.run = std::move(made_by);
  const nlohmann::json summary_json = s.to_json();
  std::ofstream summary(fs::path(o.out) / "summary.json"), text(fs::path(o.out) / "summary.txt");
  summary << summary_json.dump(2) << '\n';
  text << s.to_text();
  csv.close();
  summary.close();
  text.close();
  if (mcap) mcap->finish(sp::read_text(o.scenario), summary_json);
  if (!csv || !summary || !text) {
    std::cerr << "error: writing the outputs into " << o.out << " failed (disk full?)\n";
    return kExitError;
  }
  if (!o.quiet) std::cout << s.to_text() << skein::cli::outputs_line(o.out) << "\n";
  if (o.plot) skein::cli::plot_run(o.out, o.quiet);
  if (stopped) return sp::kExitInterrupted;
  return s.pass ? 0 : kExitFail;
}

}  // namespace

/// --mcap-compression, its names those of skein::mcap::parse_compression.
void add_mcap_compression(CLI::App* app, std::string* into) {
  app->add_option("--mcap-compression", *into, "flight.mcap's chunks: zstd, lz4 or none")
      ->check([](const std::string& name) {
        try {
          skein::mcap::parse_compression(name);
          return std::string();
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
      })
      ->capture_default_str();
}

int main(int argc, char** argv) {
  CLI::App app{"skein: a distributed quadrotor formation (leader MPC/LQT, follower consensus + MPC)"};
  app.require_subcommand(1);
  app.footer("Exit status: 0 pass, 1 a pass criterion failed, 2 bad input, 3 runtime error, 130 interrupted.");

  std::vector<std::string> files;
  auto* validate = app.add_subcommand("validate", "Check scenario files without running them");
  validate->add_option("SCENARIO", files, "Scenario YAML files")->required()->check(CLI::ExistingFile);

  auto* schema = app.add_subcommand("schema", "Print every scenario key with its type and range (Markdown; docs/scenario-schema.md)");

  std::string scenario, out;
  bool quiet = false;
  SimOptions simo;
  bool no_mcap = false;
  auto* sim = app.add_subcommand("sim", "Run a scenario with every vehicle in one process");
  sim->add_option("SCENARIO", simo.scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  sim->add_option("--out", simo.out, "Output folder (default runs/<scenario name>)");
  sim->add_flag("-q,--quiet", simo.quiet, "Print nothing but errors");
  sim->add_flag("--plot", simo.plot, "Draw the figures (skein plot) afterwards");
  sim->add_flag("--force", simo.force, "Clear the output folder if it holds a previous run");
  sim->add_flag("--no-mcap", no_mcap, "Write no flight.mcap (the recording for Foxglove, Lichtblick, PlotJuggler)");
  add_mcap_compression(sim, &simo.mcap_compression);
  sim->add_option("--threads", simo.threads, "Threads that step the vehicles (default: one per core); the outputs\n"
                                             "are the same bytes at any number")
      ->check(CLI::Range(1, 256));
  bool force = false;

  skein::cli::RunOptions ro;
  auto* run = app.add_subcommand("run", "Fly a scenario distributed: one skein-agent process per vehicle and a skein-monitor, on DDS over loopback");
  run->add_option("SCENARIO", ro.scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  run->add_option("--out", ro.out, "Output folder (default runs/<scenario name>)");
  run->add_option("--mode", ro.mode, "lockstep (deterministic, equals skein sim) or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  run->add_option("--speed", ro.speed, "Realtime: simulated seconds per wall second")
      ->check(sp::finite_in(0, 1000, true))
      ->capture_default_str();
  run->add_option("--domain", ro.domain, "DDS domain id (one swarm per domain; default: the first of 0-9 that no\n"
                                         "other skein run on this machine holds, printed)")
      ->check(CLI::Range(0, 230));
  run->add_option("--presence-timeout", ro.presence_timeout_s, "Seconds every process waits for the whole swarm")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  run->add_flag("--plot", ro.plot, "Draw the figures (skein plot) afterwards");
  bool run_no_mcap = false;
  run->add_flag("--no-mcap", run_no_mcap, "Write no flight.mcap (the recording for Foxglove, Lichtblick, PlotJuggler)");
  add_mcap_compression(run, &ro.mcap_compression);
  run->add_flag("--force", ro.force, "Clear the output folder if it holds a previous run");
  run->add_option("--http", ro.http_port, "Serve the monitor's live view at http://127.0.0.1:PORT/ (a browser's top view of the swarm)")
      ->check(CLI::Range(1, 65535));
  std::vector<std::string> kill_specs, restart_specs;
  auto id_at_time = [](bool monitor_ok) {
    return [monitor_ok](const std::string& v) -> std::string {
      const auto at = v.find('@');
      const std::string bad = "expected ID@T (a vehicle id and a flight time in s), got '" + v + "'";
      try {
        if (at == std::string::npos || !(std::stod(v.substr(at + 1)) >= 0)) return bad;
        if (monitor_ok && (v.substr(0, at) == "monitor" || v.substr(0, at) == "relay")) return "";
        return std::stoi(v.substr(0, at)) >= 0 ? "" : bad;
      } catch (const std::exception&) {
        return bad;
      }
    };
  };
  run->add_option("--kill", kill_specs,
                  "ID@T, monitor@T or relay@T: SIGKILL vehicle ID's agent (or the monitor, or the relay) at flight time T s\n"
                  "(realtime; repeatable)")
      ->check(id_at_time(true));
  run->add_option("--restart", restart_specs,
                  "ID@T: start vehicle ID's agent again at flight time T s, rejoining from 4 m above its slot (realtime; repeatable)")
      ->check(id_at_time(false));
  run->add_flag("-q,--quiet", ro.quiet, "Print nothing but errors");
  run->add_option("--secure", ro.security, "Fly with DDS Security: the key folder of `skein keys` for this scenario")
      ->check(CLI::ExistingDirectory);
  run->add_flag("--relay", ro.relay, "Carry the states through a skein-relay: each agent takes one batch of every\n"
                                     "state a step instead of one sample per vehicle (large swarms; docs/scale.md)")
      ->excludes("--secure");
  run->add_flag("--multicast", ro.multicast, "One-to-many delivery: discovery and data by multicast on loopback, so a\n"
                                             "sample every vehicle reads is sent once and the monitor listens for free;\n"
                                             "inside a network namespace whose lo carries multicast (docs/network.md)");
  run->add_option("--spread", ro.spread, "Realtime: spread the vehicles' control steps over this fraction of a period\n"
                                         "(vehicle of rank r of N starts its steps r/N of it late), so that they do not\n"
                                         "all wake, compute and publish at the same instant (docs/scale.md)")
      ->check(sp::finite_in(0, 1))
      ->capture_default_str();

  std::string plot_dir;
  auto* plot_cmd = app.add_subcommand("plot", "Draw a run's figures (PNG, with gnuplot) and an index.html beside its summary");
  plot_cmd->add_option("DIR", plot_dir, "Run folder holding timeseries.csv and summary.json")->required();
  plot_cmd->add_flag("-q,--quiet", quiet, "Print nothing but errors");
  std::string plot_with;
  plot_cmd->add_option("--with", plot_with, "Another run to draw beside (e.g. the same case without avoidance)");

  skein::cli::SweepOptions so;
  so.jobs = static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
  std::vector<std::string> cons{"on"}, comp{"on"};
  auto* sweep = app.add_subcommand("sweep", "Fly a scenario in skein sim over a grid of network impairments, in parallel processes; sweep.csv and degradation curves");
  sweep->add_option("SCENARIO", so.scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  sweep->add_option("--delay-ms", so.delay_ms, "One-way delays to try, ms (e.g. 0,50,100,200)")->delimiter(',')
      ->check(sp::finite_in(0, 10000));
  sweep->add_option("--jitter-ms", so.jitter_ms, "Jitters (uniform +-), ms")->delimiter(',')->check(sp::finite_in(0, 10000));
  sweep->add_option("--loss", so.loss, "Loss rates, fractions of samples (e.g. 0,0.1,0.3)")->delimiter(',')
      ->check(sp::finite_in(0, 0.99));
  sweep->add_option("--burst", so.mean_burst, "Mean loss burst, samples (1: independent loss; > 1: Gilbert-Elliott)")
      ->check(sp::finite_in(1, 1000))->capture_default_str();
  sweep->add_option("--seeds", so.seeds, "Seeds per grid point: each reseeds the network's draws, and in the model the weather's and\nthe sensors' (seed k: atmosphere.seed + k - 1)")->check(CLI::Range(1, 1000))->capture_default_str();
  sweep->add_option("--jobs", so.jobs, "Parallel processes")->check(CLI::Range(1, 256))->capture_default_str();
  sweep->add_option("--consensus", cons, "Consensus: on, off or on,off")->delimiter(',')->check(CLI::IsMember({"on", "off"}));
  sweep->add_option("--compensation", comp, "Delay compensation: on, off or on,off")->delimiter(',')
      ->check(CLI::IsMember({"on", "off"}));
  sweep->add_option("--out", so.out, "Output folder (default runs/sweep-<scenario name>)");
  sweep->add_option("--rate-kbps", so.rate_kbps,
                    "Shared channel rates to try, kbit/s (0: unlimited; the model's network.rate_kbps, the wire's\n"
                    "skein-netem --rate-kbps)")
      ->delimiter(',')
      ->check(sp::finite_in(0, 1e6));
  sweep->add_option("--queue-kb", so.queue_kb, "The channel's tail-drop queue, kB")->check(sp::finite_in(2, 1e5))->capture_default_str();
  sweep->add_flag("--multicast", so.multicast,
                  "One-to-many delivery: the model's network.delivery multicast; the wire's skein run --multicast\n"
                  "(its namespace's lo carries multicast)");
  sweep->add_flag("-q,--quiet", so.quiet, "Print nothing but errors");
  sweep->add_flag("--force", so.force, "Clear --out when it holds a previous sweep or run (refused without it)");
  sweep->add_flag("--wire", so.wire,
                  "Also fly every grid point on real packets, one at a time: skein run --mode realtime --speed 1 in a\n"
                  "network namespace of the sweep's own, skein-netem impairing every packet (jitter uniform, loss\n"
                  "bursty with --burst). Needs root and netfilter queues; each run is bounded by its flight plus\n"
                  "120 s; the namespace is deleted on every exit but SIGKILL. The scenario must have no network:");
  sweep->add_option("--netns", so.netns, "--wire: the network namespace to create (default skein-sweep-<pid>)");
  sweep->add_option("--domain", so.domain, "--wire: the DDS domain of the runs (default 200 + pid % 30)")->check(CLI::Range(0, 230));
  sweep->add_option("--queue", so.queue, "--wire: skein-netem's netfilter queue number (default 1000 + pid % 1000)")
      ->check(CLI::Range(0, 65535));

  std::string keys_dir;
  int keys_days = 365;
  bool keys_check = false;
  auto* keys = app.add_subcommand("keys", "Make a swarm's DDS Security credentials: two CAs, an identity per process, the signed\n"
                                          "governance and least-privilege permissions (docs/security.md)");
  keys->add_option("DIR", keys_dir, "Key folder to create (the CA keys go into DIR/ca-private, never deployed)")->required();
  keys->add_option("--scenario", scenario, "The scenario the credentials are for (its vehicles and leader)")
      ->required()
      ->check(CLI::ExistingFile);
  keys->add_option("--days", keys_days, "Validity of the certificates and permissions, days")
      ->check(CLI::Range(1, 3650))
      ->capture_default_str();
  keys->add_flag("--force", force, "Replace the keys in DIR (only a folder that holds skein keys)");
  keys->add_flag("--check", keys_check, "Check the credentials in DIR instead of making them (exit 2 on a problem)");

  // Subcommands that judge no flight exit 0 when they did what was asked.
  for (CLI::App* c : {validate, schema, plot_cmd, keys})
    c->footer("Exit status: 0 done (validate: every file is valid), 2 bad input, 3 runtime error.");
  if (const auto rc = sp::parse_command_line(app, argc, argv)) return *rc;
  try {
    if (*keys)
      return keys_check ? skein::cli::check_keys(keys_dir, scenario, false)
                        : skein::cli::make_keys(keys_dir, scenario, keys_days, force);
    if (*validate) return cmd_validate(files);
    if (*schema) {
      std::cout << skein::schema_markdown();
      return 0;
    }
    if (*sim) {
      simo.mcap = !no_mcap;
      return cmd_sim(simo, sp::provenance("skein sim", argc, argv));
    }
    if (*run) {
      if (ro.mode != "realtime" && run->count("--spread") > 0) {
        std::cerr << "error: --spread: a lockstep step starts when its inputs have come; --spread is for --mode realtime\n";
        return kExitBadInput;
      }
      if (ro.mode != "realtime" && run->count("--speed") > 0) {
        std::cerr << "error: --speed: lockstep runs as fast as the processes go; --speed is for --mode realtime\n";
        return kExitBadInput;
      }
      for (const auto& k : restart_specs)
        ro.restarts.emplace_back(std::stoi(k.substr(0, k.find('@'))), std::stod(k.substr(k.find('@') + 1)));
      for (const auto& k : kill_specs) {
        const std::string who = k.substr(0, k.find('@'));
        const int id = who == "monitor" ? ro.kKillMonitor : who == "relay" ? ro.kKillRelay : std::stoi(who);
        ro.kills.emplace_back(id, std::stod(k.substr(k.find('@') + 1)));
      }
      ro.made_by = sp::provenance("skein run", argc, argv);
      ro.mcap = !run_no_mcap;
      return skein::cli::run_swarm(ro);
    }
    if (*plot_cmd) return skein::cli::plot_run(plot_dir, quiet, plot_with);
    if (*sweep) {
      so.consensus.clear();
      so.compensation.clear();
      for (const auto& c : cons) so.consensus.push_back(c == "on");
      for (const auto& c : comp) so.compensation.push_back(c == "on");
      skein::process::install_stop_handlers();
      return skein::cli::run_sweep(so);
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitBadInput;
}
