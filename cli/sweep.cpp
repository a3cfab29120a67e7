// `skein sweep`: a grid of network impairments over one scenario, flown in `skein sim` in
// parallel processes; one CSV row per run, and degradation curves (docs/network.md).
#include "sweep.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "launch.hpp"
#include "skein/link/network.hpp"
#include "skein/mission/completion.hpp"
#include "skein/process/process.hpp"
#include "skein/sim/sim.hpp"

namespace fs = std::filesystem;

namespace skein::cli {
namespace {

struct Run {
  double delay_ms, jitter_ms, loss, rate_kbps;
  bool consensus, compensation;
  int seed;
  bool wire;  // on real packets (skein run in a namespace, skein-netem), else in the model (skein sim)
};

/// What one run hands back to the sweep, by name: its verdict and what it measured. A child
/// writes it as JSON (rows/<i>.json), the sweep reads it back; NaN (not measured) is null.
struct Record {
  bool pass = false;
  double steady_rms_formation_error_m = NAN, max_turn_formation_error_m = NAN, max_formation_error_m = NAN,
         min_separation_m = NAN;
  double tracking_s = NAN, extrapolating_s = NAN, hover_s = NAN;  // time per mode, per follower
  double leader_changes = NAN;
  double states_lost = NAN, references_lost = NAN;  // the receivers' sequence gaps (wire only)
  double line_loss = NAN;                           // the fraction of packets skein-netem dropped (wire only)
  double channel_kbit_per_s = NAN;  // offered to the channel: the model's over the flight, the wire's median second
  double sent_kB_per_vehicle_s = NAN;  // what the vehicles' writers sent (summary.json traffic; wire only)
};

/// The measured fields, each once: its name (sweep.csv's column, the JSON key) and member.
struct Field {
  const char* name;
  double Record::*member;
};
const Field kMeasured[] = {
    {"steady_rms_formation_error_m", &Record::steady_rms_formation_error_m},
    {"max_turn_formation_error_m", &Record::max_turn_formation_error_m},
    {"max_formation_error_m", &Record::max_formation_error_m},
    {"min_separation_m", &Record::min_separation_m},
    {"tracking_s", &Record::tracking_s},
    {"extrapolating_s", &Record::extrapolating_s},
    {"hover_s", &Record::hover_s},
    {"leader_changes", &Record::leader_changes},
    {"states_lost", &Record::states_lost},
    {"references_lost", &Record::references_lost},
    {"line_loss", &Record::line_loss},
    {"channel_kbit_per_s", &Record::channel_kbit_per_s},
    {"sent_kB_per_vehicle_s", &Record::sent_kB_per_vehicle_s},
};

nlohmann::json to_json(const Record& r) {
  nlohmann::json j{{"pass", r.pass}};
  for (const Field& f : kMeasured) j[f.name] = std::isfinite(r.*f.member) ? nlohmann::json(r.*f.member) : nlohmann::json();
  return j;
}

Record record_from_json(const nlohmann::json& j) {
  Record r;
  r.pass = j.at("pass").get<bool>();
  for (const Field& f : kMeasured)
    if (j.contains(f.name) && j[f.name].is_number()) r.*f.member = j[f.name].get<double>();
  return r;
}

/// A run's record from its summary.json (docs/metrics.md); the line's loss and offered rate
/// are the wire's (NaN in the model, whose channel's is in its summary).
Record record_from_summary(const nlohmann::json& summary, double line_loss = NAN, double line_kbit_per_s = NAN) {
  auto number = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : NAN; };
  const nlohmann::json& m = summary.at("metrics");
  Record r;
  r.pass = summary.value("pass", false);
  r.steady_rms_formation_error_m = number(m.value("steady_rms_formation_error_m", nlohmann::json()));
  r.max_turn_formation_error_m = number(m.value("max_turn_formation_error_m", nlohmann::json()));
  r.max_formation_error_m = number(m.value("max_formation_error_m", nlohmann::json()));
  r.min_separation_m = number(m.value("min_separation_m", nlohmann::json()));
  const nlohmann::json& modes = m.at("mode_time_s");
  r.tracking_s = number(modes.value("tracking", nlohmann::json()));
  r.extrapolating_s = number(modes.value("extrapolating", nlohmann::json()));
  r.hover_s = number(modes.value("hover", nlohmann::json()));
  r.leader_changes = 0;
  for (const auto& f : summary.value("faults", nlohmann::json::array())) r.leader_changes += f.value("kind", "") == "leader_change";
  if (summary.contains("link"))
    for (const auto& t : summary["link"].value("topics", nlohmann::json::array())) {
      // states, and references (or the trajectories they are made from)
      double& lost = t.value("topic", "").find("state") != std::string::npos ? r.states_lost : r.references_lost;
      lost = number(t.value("lost", nlohmann::json()));
    }
  r.line_loss = line_loss;
  r.channel_kbit_per_s = summary.contains("channel") ? number(summary["channel"].value("offered_kbit_per_s", nlohmann::json()))
                                                     : line_kbit_per_s;
  if (summary.contains("traffic"))
    r.sent_kB_per_vehicle_s = 1e-3 * number(summary["traffic"].value("bytes_per_vehicle_second", nlohmann::json()));
  return r;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

skein::Scenario variant(const skein::Scenario& base, const Run& r, const SweepOptions& o) {
  const double burst = o.mean_burst;
  skein::Scenario sc = base;
  skein::Impairment& m = sc.network.all;
  m.delay_s = r.delay_ms * 1e-3;
  m.jitter_s = r.jitter_ms * 1e-3;
  m.loss = 0.0;
  m.bursty = false;
  if (r.loss > 0 && burst > 1) {
    m.bursty = true;
    m.p_bad_to_good = 1.0 / burst;
    m.p_good_to_bad = r.loss * m.p_bad_to_good / (1.0 - r.loss);
    m.loss_bad = 1.0;
    m.loss_good = 0.0;
  } else {
    m.loss = r.loss;
  }
  sc.network.channel.rate_bps = r.rate_kbps * 1000.0;
  sc.network.channel.queue_bytes = o.queue_kb * 1000.0;
  sc.network.multicast = o.multicast;
  sc.network.seed = static_cast<std::uint64_t>(r.seed);
  // The weather and the sensors too (the sensors draw from the atmosphere's seed): seed 1
  // flies the scenario's own, seed k its (k - 1)th successor.
  sc.atmosphere.seed = base.atmosphere.seed + static_cast<std::uint64_t>(r.seed - 1);
  if (!r.consensus) sc.controller.consensus.gain = 0.0;
  sc.controller.delay_compensation = r.compensation;
  skein::complete(&sc);  // what the variant changed may change what is derived from it
  return sc;
}

// sweep.csv: what makes the run, then pass, then what it measured (kMeasured, in order).
const char* kRunColumns = "source,delay_ms,jitter_ms,loss,mean_burst,rate_kbps,delivery,consensus,compensation,seed,pass";

std::string csv_header() {
  std::string h = kRunColumns;
  for (const Field& f : kMeasured) h += std::string(",") + f.name;
  return h;
}

std::string csv_row(const Run& r, const SweepOptions& so, const Record& rec) {
  std::ostringstream o;
  o << (r.wire ? "wire" : "model") << ',' << num(r.delay_ms) << ',' << num(r.jitter_ms) << ',' << num(r.loss) << ','
    << num(so.mean_burst) << ',' << num(r.rate_kbps) << ',' << (so.multicast ? "multicast" : "unicast") << ','
    << (r.consensus ? "on" : "off") << ',' << (r.compensation ? "on" : "off") << ',' << r.seed
    << ',' << (rec.pass ? 1 : 0);
  for (const Field& f : kMeasured) o << ',' << num(rec.*f.member);
  return o.str();
}

/// Writes a run's record where the sweep collects it; false when it could not.
bool write_record(const fs::path& path, const Record& r) {
  std::ofstream f(path);
  f << to_json(r).dump() << "\n";
  f.close();
  return static_cast<bool>(f);
}

/// Runs argv (no shell) to completion with its output into log; its exit status, or -1.
int run_to_end(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = spawn(argv, log);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string find_program(const std::string& name) {
  for (const char* d : {"/usr/sbin/", "/sbin/", "/usr/bin/", "/bin/"})
    if (access((std::string(d) + name).c_str(), X_OK) == 0) return d + name;
  return name;
}


/// Waits for a child for at most limit_s (0: no bound); on the bound or a stop request it
/// is sent SIGTERM, then SIGKILL 5 s later. Its wait status, or -1 when it had to be stopped.
int wait_bounded(pid_t pid, double limit_s, bool* stopped) {
  const auto t0 = std::chrono::steady_clock::now();
  bool termed = false;
  for (;;) {
    int status = 0;
    const pid_t got = waitpid(pid, &status, WNOHANG);
    if (got == pid) return termed ? -1 : status;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!termed && ((limit_s > 0 && el > limit_s) || process::stop_requested())) {
      *stopped = process::stop_requested();
      kill(pid, SIGTERM);
      termed = true;
    }
    if (termed && el > limit_s + 5.0) kill(pid, SIGKILL);
    usleep(20000);
  }
}

/// The wire: a network namespace of the sweep's own, with skein-netem on its loopback and
/// one real-time distributed run (skein run) inside it at a time (docs/network.md).
struct Wire {
  std::string netns, bin, ip;
  int domain = 0, queue = 0;
};

/// One grid point on real packets, in folder out. "" or why it could not be flown.
std::string fly_wire(const Wire& w, const std::string& scenario, double duration_s, const Run& r, const SweepOptions& o,
                     const fs::path& out, nlohmann::json* summary, double* line_loss, double* line_kbit_per_s,
                     bool* stopped) {
  fs::create_directories(out);
  std::vector<std::string> netem{w.bin + "/skein-netem", "--netns", w.netns, "--queue", std::to_string(w.queue),
                                 "--delay-ms", num(r.delay_ms), "--jitter-ms", num(r.jitter_ms), "--seed",
                                 std::to_string(r.seed), "--duration", num(duration_s + 180),
                                 "--stats", (out / "line.json").string()};
  if (r.loss > 0) netem.insert(netem.end(), {"--loss", num(r.loss), "--burst", num(o.mean_burst)});
  if (r.rate_kbps > 0) netem.insert(netem.end(), {"--rate-kbps", num(r.rate_kbps), "--queue-kb", num(o.queue_kb)});
  const pid_t line = spawn(netem, out / "netem.log");
  // The rule is in once the line says where it queues; a line that ends first failed.
  for (int i = 0; read_text(out / "netem.log").find(" on lo") == std::string::npos; ++i) {
    int status = 0;
    if (waitpid(line, &status, WNOHANG) == line || i > 500) {
      if (i > 500) kill(line, SIGKILL), waitpid(line, &status, 0);
      return "skein-netem did not start: " + read_text(out / "netem.log");
    }
    usleep(10000);
  }
  std::vector<std::string> run_args{w.ip, "netns", "exec", w.netns, w.bin + "/skein", "run", scenario, "--mode",
                                    "realtime", "--speed", "1", "--domain", std::to_string(w.domain), "--out",
                                    (out / "run").string(), "--force", "-q"};
  if (o.multicast) run_args.push_back("--multicast");
  const pid_t run = spawn(run_args, out / "run.log");
  const int status = wait_bounded(run, duration_s + 120, stopped);
  kill(line, SIGTERM);
  int line_status = 0;
  waitpid(line, &line_status, 0);
  if (status < 0) return *stopped ? "stopped" : "the run did not end within the flight plus 120 s (run.log)";
  if (!WIFEXITED(status) || WEXITSTATUS(status) > 1)
    return "skein run " + describe_status(status) + " (" + (out / "run.log").string() + ")";
  try {
    // What crossed the line (skein-netem --stats): its drops, the loss draws' and the
    // channel's tail's, and what its median second offered.
    const nlohmann::json crossed = nlohmann::json::parse(read_text(out / "line.json"));
    const double datagrams = crossed.at("datagrams").get<double>();
    *line_loss =
        datagrams > 0 ? (crossed.at("lost").get<double>() + crossed.at("tail_dropped").get<double>()) / datagrams : NAN;
    *line_kbit_per_s = crossed.value("offered_kbit_per_s_median_second", NAN);
  } catch (const std::exception& e) {
    return "skein-netem did not say what crossed the line (" + (out / "line.json").string() + "): " + e.what();
  }
  try {
    *summary = nlohmann::json::parse(read_text(out / "run" / "summary.json"));
  } catch (const std::exception& e) {
    return std::string("no summary.json from the run: ") + e.what();
  }
  return "";
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Metric {
  const char* column;
  double Record::*member;
  const char* label;
  bool worst_is_max;   // the worst over seeds: the largest (errors, hover) or the smallest (separation)
  double criterion;    // NaN: none drawn
};

/// 1, 2 and 5 of every decade from 1e-6 to 1e4, as gnuplot's tic list.
std::string log_tics() {
  std::ostringstream t;
  for (int e = -6; e <= 4; ++e)
    for (int m : {1, 2, 5}) t << (e == -6 && m == 1 ? "" : ", ") << m << "e" << e;
  return t.str();
}

/// Writes the per-point aggregates and a gnuplot script; returns the PNG names.
std::vector<std::string> draw(const fs::path& dir, const skein::Scenario& sc, const std::vector<Run>& runs,
                              const std::vector<Record>& records, int seeds, bool quiet) {
  const skein::Criteria& c = sc.criteria;
  const std::vector<Metric> metrics{
      {"steady_rms_formation_error_m", &Record::steady_rms_formation_error_m, "steady RMS formation error (m)", true,
       c.steady_rms_formation_error_m.value_or(NAN)},
      {"max_formation_error_m", &Record::max_formation_error_m, "max formation error (m)", true,
       c.max_formation_error_m.value_or(NAN)},
      {"min_separation_m", &Record::min_separation_m, "min separation (m)", false, c.min_separation_m.value_or(NAN)},
      {"hover_s", &Record::hover_s, "time in hover per follower (s)", true, NAN}};
  // One data block per (axis, slice): x, then median and worst per metric.
  std::ostringstream gp;
  // One curve per slice can be many: the legend goes beside the plot, one entry per slice
  // (its median, solid; its worst over seeds dashed in the same colour), and one for dashed.
  gp << "set terminal pngcairo size 1200,700 noenhanced\nset datafile separator ','\nset grid\n"
        "set key outside right top font ',9'\n";
  std::vector<std::string> pngs;
  // The axes: x of each run along it, its label, and the slice of the others a curve is.
  struct Axis {
    const char* name;
    double (*x)(const Run&);
    const char* xlabel;
    const char* against;
  };
  const Axis axes[] = {
      {"delay", [](const Run& r) { return r.delay_ms; }, "delay (ms)", "one-way delay"},
      {"loss", [](const Run& r) { return r.loss; }, "loss (fraction of samples)", "loss rate"},
      {"rate", [](const Run& r) { return r.rate_kbps; }, "channel rate (kbit/s)", "shared channel rate"}};
  for (const Axis& a : axes) {
    const char* axis = a.name;
    const std::string along = axis;
    std::map<std::string, std::map<double, std::vector<size_t>>> groups;  // variant -> x -> runs
    // One curve per slice of the other axes, named by it: every run is on a curve of each figure.
    for (size_t i = 0; i < runs.size(); ++i) {
      const Run& r = runs[i];
      std::string v = r.wire ? "wire" : "model";
      if (along != "delay") v += ", delay " + num(r.delay_ms) + " ms";
      if (along != "loss") v += ", loss " + num(r.loss);
      if (along != "rate" && r.rate_kbps > 0) v += ", " + num(r.rate_kbps) + " kbit/s";
      if (r.jitter_ms > 0) v += ", jitter " + num(r.jitter_ms) + " ms";
      if (!r.consensus) v += ", consensus off";
      if (!r.compensation) v += ", compensation off";
      groups[v][a.x(r)].push_back(i);
    }
    size_t xs = 0;
    for (const auto& [v, g] : groups) xs = std::max(xs, g.size());
    if (xs < 2) continue;  // nothing varies along this axis
    const fs::path dat = dir / (std::string("by_") + axis + ".csv");
    std::ofstream d(dat);
    std::vector<std::string> names;
    for (const auto& [v, g] : groups) {
      names.push_back(v);
      d << "# " << v << "\n";
      for (const auto& [x, idx] : g) {
        d << num(x);
        for (const Metric& m : metrics) {
          std::vector<double> vals;
          for (size_t i : idx) vals.push_back(records[i].*m.member);
          double worst = m.worst_is_max ? -1e300 : 1e300;
          for (double x2 : vals)
            if (std::isfinite(x2)) worst = m.worst_is_max ? std::max(worst, x2) : std::min(worst, x2);
          d << ',' << num(median(vals)) << ',' << (std::abs(worst) < 1e299 ? num(worst) : "");
        }
        d << "\n";
      }
      d << "\n\n";
    }
    for (size_t mi = 0; mi < metrics.size(); ++mi) {
      const Metric& m = metrics[mi];
      const std::string png = std::string(m.column) + "_by_" + axis + ".png";
      pngs.push_back(png);
      gp << "set output '" << (dir / png).string() << "'\n";
      gp << "set title '" << m.label << " against " << a.against << " (" << sc.name
         << "; solid: median, dashed: worst over seeds)'\n";
      gp << "set xlabel '" << a.xlabel << "'\nset ylabel '" << m.label << "'\n";
      const bool logy = std::string(m.column) != "min_separation_m" && std::string(m.column) != "hover_s";
      // A log axis labelled at 1, 2 and 5 of every decade (gnuplot's own: at each decade
      // only, three labels for a figure that spans two decades).
      gp << (logy ? "set logscale y\nset format y '%g'\nset ytics (" + log_tics() + ")\n"
                  : "unset logscale y\nset format y '% g'\nset ytics autofreq\n");
      gp << "plot ";
      for (size_t b = 0; b < names.size(); ++b) {
        const int cm = 2 + 2 * static_cast<int>(mi), cw = cm + 1;
        gp << (b ? ", " : "") << "'" << dat.string() << "' index " << b << " using 1:" << cm
           << " with linespoints lw 2 lc " << b + 1 << " title '" << names[b] << "', '" << dat.string()
           << "' index " << b << " using 1:" << cw << " with linespoints dt 2 lc " << b + 1 << " notitle";
      }
      // The worst lines share their slice's colour; one entry says what dashed means.
      if (seeds > 1) gp << ", NaN with lines dt 2 lw 1 lc rgb 'black' title 'dashed: worst over seeds'";
      if (std::isfinite(m.criterion)) gp << ", " << m.criterion << " with lines lc rgb 'red' dt 3 title 'criterion'";
      gp << "\n";
    }
  }
  const fs::path script = dir / "sweep.gp";
  std::ofstream(script) << gp.str();
  const std::string cmd = "gnuplot '" + script.string() + "' 2> '" + (dir / "sweep.gp.log").string() + "'";
  if (!pngs.empty() && std::system(cmd.c_str()) != 0 && !quiet)
    std::cerr << "warning: gnuplot failed (" << (dir / "sweep.gp.log").string() << "); sweep.csv is complete\n";
  return pngs;
}

}  // namespace

int run_sweep(const SweepOptions& o) {
  const std::optional<skein::Scenario> loaded = load_or_report(o.scenario);
  if (!loaded) return process::kExitBadInput;
  const skein::Scenario& base = *loaded;
  std::vector<Run> runs;
  for (bool wire : {false, true}) {
    if (wire && !o.wire) continue;
    for (bool cons : o.consensus)
      for (bool comp : o.compensation)
        for (double d : o.delay_ms)
          for (double j : o.jitter_ms)
            for (double l : o.loss)
              for (double rate : o.rate_kbps)
                for (int s = 1; s <= o.seeds; ++s) runs.push_back(Run{d, j, l, rate, cons, comp, s, wire});
  }
  // Check every variant before flying any: a bad grid runs nothing.
  for (const Run& r : runs) {
    try {
      (void)variant(base, r, o);
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: the grid point delay " << r.delay_ms << " ms, jitter " << r.jitter_ms << " ms, loss "
                << r.loss << ": " << e.what() << "\n";
      return process::kExitBadInput;
    }
  }
  // The model's grid point replaces the scenario's own impairment of every link, its channel
  // and its seed (its per-link rules and partitions stay): say so rather than drop it quietly.
  if (const skein::Impairment& own = base.network.all; !o.wire && !o.quiet && (own.any() || base.network.channel.rate_bps > 0)) {
    std::cerr << "warning: " << o.scenario << ": its network: section (delay " << own.delay_s * 1e3 << " ms, jitter "
              << own.jitter_s * 1e3 << " ms, loss " << own.mean_loss() << ", rate "
              << base.network.channel.rate_bps * 1e-3 << " kbit/s) is replaced at every grid point by the grid's "
              << "values (--delay-ms, --jitter-ms, --loss, --burst, --rate-kbps); its links: rules and partitions stay\n";
  }
  // Seeds that cannot differ: a flight draws only from a jittered or lossy network, the
  // turbulence, the gusts and the sensors. On the wire the swarm flies the file as it is
  // (every process loads it), so only the line's draws change with the seed.
  const plant::AtmosphereParams& air = base.atmosphere;
  const bool weather = air.turbulence.enabled || air.gusts.sigma_mps > 0 || air.gusts.sigma_vertical_mps > 0 ||
                       base.sensors.enabled;
  if (o.seeds > 1 && !o.quiet) {
    if (!weather && std::find(o.jitter_ms.begin(), o.jitter_ms.end(), 0.0) != o.jitter_ms.end() &&
        std::find(o.loss.begin(), o.loss.end(), 0.0) != o.loss.end())
      std::cerr << "warning: " << o.scenario << " draws nothing at random without jitter or loss (no turbulence, "
                << "gusts or sensor noise): its points without either repeat seed 1 " << o.seeds << " times\n";
    if (o.wire && weather)
      std::cerr << "warning: --wire flies " << o.scenario << "'s own weather and sensors (atmosphere.seed "
                << air.seed << ") at every seed; only the line's draws change\n";
  }
  Wire wire;
  if (o.wire) {
    // The wire flies the scenario file as it is: only the impairment changes, on the packets.
    if (geteuid() != 0) {
      std::cerr << "error: --wire needs root (it creates a network namespace and a netfilter queue)\n";
      return process::kExitBadInput;
    }
    if (base.network.any()) {
      std::cerr << "error: " << o.scenario << ": network: the scenario models an impaired network, which would add to "
                << "the wire's impairment; --wire needs a scenario without one\n";
      return process::kExitBadInput;
    }
    if (o.consensus != std::vector<bool>{true} || o.compensation != std::vector<bool>{true}) {
      std::cerr << "error: --consensus and --compensation vary the scenario in the model only; --wire flies it as it is\n";
      return process::kExitBadInput;
    }
    wire.bin = process::executable_dir();
    wire.ip = find_program("ip");
    wire.netns = o.netns.empty() ? "skein-sweep-" + std::to_string(getpid()) : o.netns;
    wire.domain = o.domain >= 0 ? o.domain : 200 + getpid() % 30;
    wire.queue = o.queue >= 0 ? o.queue : 1000 + getpid() % 1000;
  }
  const fs::path dir = o.out.empty() ? fs::path("runs") / ("sweep-" + base.name) : fs::path(o.out);
  if (const std::string e = prepare_output(dir.string(), o.force); !e.empty()) {
    std::cerr << "error: " << e << "\n";
    return process::kExitBadInput;
  }
  fs::create_directories(dir / "rows");
  if (o.wire) {
    run_to_end({wire.ip, "netns", "del", wire.netns}, dir / "netns.log");  // a crashed sweep's of the same name
    if (run_to_end({wire.ip, "netns", "add", wire.netns}, dir / "netns.log") != 0 ||
        run_to_end({wire.ip, "-n", wire.netns, "link", "set", "lo", "up"}, dir / "netns.log") != 0 ||
        (o.multicast &&
         run_to_end({wire.ip, "-n", wire.netns, "link", "set", "lo", "multicast", "on"}, dir / "netns.log") != 0)) {
      std::cerr << "error: cannot create the network namespace " << wire.netns << ": " << read_text(dir / "netns.log");
      return process::kExitError;
    }
  }
  // The namespace goes with the sweep, however it ends (but SIGKILL).
  struct NetnsGuard {
    const Wire* w;
    fs::path log;
    ~NetnsGuard() {
      if (w) run_to_end({w->ip, "netns", "del", w->netns}, log);
    }
  } guard{o.wire ? &wire : nullptr, dir / "netns.log"};
  const bool tty = isatty(STDERR_FILENO) && !o.quiet;
  const auto t0 = std::chrono::steady_clock::now();
  size_t done = 0, crashed = 0;
  auto report = [&](bool final) {
    if (o.quiet) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // No ETA before a run has ended: nothing to estimate it from.
    char eta[32] = "";
    if (done && !final)
      std::snprintf(eta, sizeof eta, ", ETA %.0f s", el / static_cast<double>(done) * static_cast<double>(runs.size() - done));
    if (tty || final || (done * 10 / runs.size()) != ((done - 1) * 10 / runs.size()))
      std::fprintf(stderr, "%ssweep: %zu/%zu runs (%.0f%%), %.0f s%s%s", tty ? "\r" : "", done, runs.size(),
                   100.0 * static_cast<double>(done) / static_cast<double>(runs.size()), el, eta, tty && !final ? "" : "\n");
  };
  // What the sweep leaves, whole or interrupted: every finished run's row in grid order (a
  // run without a record, crashed or not flown, has none), the figures and the page.
  auto finish = [&](bool interrupted) {
    if (interrupted) std::cerr << "\nsweep: interrupted after " << done << " of " << runs.size() << " runs\n";
    // Collect the records in grid order; a run without one (it crashed) has no row.
    std::ofstream csv(dir / "sweep.csv");
    csv << csv_header() << "\n";
    std::vector<Record> records(runs.size());
    int failing = 0;
    size_t rows = 0;
    for (size_t i = 0; i < runs.size(); ++i) {
      std::ifstream f(dir / "rows" / (std::to_string(i) + ".json"));
      if (!f) continue;
      try {
        records[i] = record_from_json(nlohmann::json::parse(f));
      } catch (const std::exception& e) {
        std::cerr << "sweep: run " << i << ": its record is unreadable (" << e.what() << ")\n";
        ++crashed;
        continue;
      }
      csv << csv_row(runs[i], o, records[i]) << "\n";
      failing += !records[i].pass;
      ++rows;
    }
    csv.close();
    fs::remove_all(dir / "rows");
    const std::vector<std::string> pngs = draw(dir, base, runs, records, o.seeds, o.quiet);
    std::ofstream html(dir / "index.html");
    html << "<!doctype html><meta charset='utf-8'><title>sweep " << base.name << "</title><h1>Sweep: " << base.name
         << "</h1><p>" << rows << " of " << runs.size() << " runs" << (interrupted ? " (the sweep was interrupted)" : "")
         << " (" << failing << " failing their criteria, " << crashed
         << " crashed); one row per run in <a href='sweep.csv'>sweep.csv</a>; mean burst " << o.mean_burst
         << " samples; medians solid, worst over " << o.seeds << " seeds dashed."
         << (o.wire ? " Model: skein sim under the scenario's network model; wire: skein run (real time, one process per "
                      "vehicle) on real packets impaired by skein-netem, the same grid, side by side."
                    : "")
         << "</p>\n";
    for (const std::string& p : pngs) html << "<p><img src='" << p << "' alt='" << p << "'></p>\n";
    if (pngs.empty())
      html << "<p>No figures: no axis of this grid has two points (a curve needs at least two delays, two loss "
              "rates or two channel rates). The runs are in sweep.csv.</p>\n";
    if (!o.quiet)
      std::cout << "sweep " << base.name << ": " << rows << " of " << runs.size() << " runs, " << failing
                << " failing their criteria, "
                << crashed << " crashed; " << (dir / "sweep.csv").string() << ", " << (dir / "index.html").string() << "\n";
    if (interrupted) return process::kExitInterrupted;
    if (crashed) return process::kExitError;
    return failing ? process::kExitFail : 0;
  };
  // The model's runs, in parallel processes.
  std::map<pid_t, size_t> running;
  size_t next = 0;
  const size_t model_runs = static_cast<size_t>(std::count_if(runs.begin(), runs.end(), [](const Run& r) { return !r.wire; }));
  while (done < model_runs) {
    if (process::stop_requested()) {
      for (const auto& [pid, i] : running) kill(pid, SIGTERM);
      while (wait(nullptr) > 0) {
      }
      return finish(true);
    }
    while (next < model_runs && running.size() < static_cast<size_t>(o.jobs)) {
      const pid_t pid = fork();
      if (pid < 0) {
        std::cerr << "error: fork failed\n";
        return process::kExitError;
      }
      if (pid == 0) {
        // A stop ends a model run at once: it leaves no record, and so no row.
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        const Run& r = runs[next];
        const monitor::Summary s = sim::run(variant(base, r, o), nullptr);
        _exit(write_record(dir / "rows" / (std::to_string(next) + ".json"), record_from_summary(s.to_json())) ? 0 : 3);
      }
      running[pid] = next++;
    }
    int status = 0;
    const pid_t pid = wait(&status);
    if (pid < 0) continue;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++crashed;
    running.erase(it);
    ++done;
    report(done == runs.size());
  }
  // The wire's, one at a time: real time on the wall clock.
  for (size_t i = model_runs; i < runs.size(); ++i) {
    nlohmann::json summary;
    double line_loss = NAN, line_kbit_per_s = NAN;
    bool stopped = false;
    const std::string why = fly_wire(wire, o.scenario, base.duration_s, runs[i], o,
                                     dir / "wire" / std::to_string(i - model_runs), &summary, &line_loss,
                                     &line_kbit_per_s, &stopped);
    if (stopped || process::stop_requested()) return finish(true);
    if (!why.empty()) {
      std::cerr << (tty ? "\n" : "") << "sweep: wire run " << i - model_runs << " (delay " << runs[i].delay_ms
                << " ms, loss " << runs[i].loss << "): " << why << "\n";
      ++crashed;
    } else {
      if (!write_record(dir / "rows" / (std::to_string(i) + ".json"), record_from_summary(summary, line_loss, line_kbit_per_s)))
        ++crashed;
    }
    ++done;
    report(done == runs.size());
  }
  return finish(false);
}

}  // namespace skein::cli
