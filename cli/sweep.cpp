// `skein sweep`: a grid of network impairments over one scenario, flown in `skein sim` in
// parallel processes; one CSV row per run, and degradation curves (docs/network.md).
#include "sweep.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "launch.hpp"
#include "skein/process/process.hpp"
#include "skein/sim/sim.hpp"

namespace fs = std::filesystem;

namespace skein::cli {
namespace {

struct Run {
  double delay_ms, jitter_ms, loss;
  bool consensus, compensation;
  int seed;
};

const char* kColumns =
    "delay_ms,jitter_ms,loss,mean_burst,consensus,compensation,seed,pass,steady_rms_formation_error_m,"
    "max_turn_formation_error_m,max_formation_error_m,min_separation_m,tracking_s,extrapolating_s,hover_s";

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

agent::Scenario variant(const agent::Scenario& base, const Run& r, double burst) {
  agent::Scenario sc = base;
  agent::Impairment& m = sc.network.all;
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
  sc.network.seed = static_cast<std::uint64_t>(r.seed);
  if (!r.consensus) sc.controller.consensus.gain = 0.0;
  sc.controller.delay_compensation = r.compensation;
  sc.validate();
  return sc;
}

std::string row(const Run& r, double burst, const monitor::Summary& s) {
  std::ostringstream o;
  o << num(r.delay_ms) << ',' << num(r.jitter_ms) << ',' << num(r.loss) << ',' << num(burst) << ','
    << (r.consensus ? "on" : "off") << ',' << (r.compensation ? "on" : "off") << ',' << r.seed << ','
    << (s.pass ? 1 : 0) << ',' << num(s.steady_rms_formation_error_m) << ',' << num(s.max_turn_formation_error_m)
    << ',' << num(s.max_formation_error_m) << ',' << num(s.min_separation_m) << ',' << num(s.mode_time_s[0]) << ','
    << num(s.mode_time_s[1]) << ',' << num(s.mode_time_s[2]);
  return o.str();
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Metric {
  const char* column;
  const char* label;
  bool worst_is_max;   // the worst over seeds: the largest (errors, hover) or the smallest (separation)
  double criterion;    // NaN: none drawn
};

/// Writes the per-point aggregates and a gnuplot script; returns the PNG names.
std::vector<std::string> draw(const fs::path& dir, const agent::Scenario& sc, const std::vector<Run>& runs,
                              const std::vector<std::vector<double>>& values, bool quiet) {
  const agent::Criteria& c = sc.criteria;
  const std::vector<Metric> metrics{
      {"steady_rms_formation_error_m", "steady RMS formation error (m)", true, c.steady_rms_formation_error_m.value_or(NAN)},
      {"max_formation_error_m", "max formation error (m)", true, c.max_formation_error_m.value_or(NAN)},
      {"min_separation_m", "min separation (m)", false, c.min_separation_m.value_or(NAN)},
      {"hover_s", "time in hover per follower (s)", true, NAN}};
  const std::vector<std::string> cols{"steady_rms_formation_error_m", "max_turn_formation_error_m", "max_formation_error_m",
                                      "min_separation_m", "tracking_s", "extrapolating_s", "hover_s"};
  auto col = [&](const char* name) { return static_cast<size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin()); };
  double min_delay = 1e300, min_loss = 1e300, min_jitter = 1e300;
  for (const Run& r : runs) {
    min_delay = std::min(min_delay, r.delay_ms);
    min_loss = std::min(min_loss, r.loss);
    min_jitter = std::min(min_jitter, r.jitter_ms);
  }
  // One data block per (axis, consensus, compensation): x, then median and worst per metric.
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,700 noenhanced\nset datafile separator ','\nset grid\nset key below\n";
  std::vector<std::string> pngs;
  for (const char* axis : {"delay", "loss"}) {
    const bool by_delay = std::string(axis) == "delay";
    std::map<std::string, std::map<double, std::vector<size_t>>> groups;  // variant -> x -> runs
    for (size_t i = 0; i < runs.size(); ++i) {
      const Run& r = runs[i];
      if (r.jitter_ms != min_jitter || (by_delay ? r.loss != min_loss : r.delay_ms != min_delay)) continue;
      const std::string v = std::string("consensus ") + (r.consensus ? "on" : "off") + ", compensation " +
                            (r.compensation ? "on" : "off");
      groups[v][by_delay ? r.delay_ms : r.loss].push_back(i);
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
          for (size_t i : idx) vals.push_back(values[i][col(m.column)]);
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
      gp << "set title '" << m.label << " against " << (by_delay ? "one-way delay" : "loss rate") << " ("
         << sc.name << ")'\n";
      gp << "set xlabel '" << (by_delay ? "delay (ms)" : "loss (fraction of samples)") << "'\nset ylabel '" << m.label << "'\n";
      const bool logy = std::string(m.column) != "min_separation_m" && std::string(m.column) != "hover_s";
      gp << (logy ? "set logscale y\n" : "unset logscale y\n");
      gp << "plot ";
      for (size_t b = 0; b < names.size(); ++b) {
        const int cm = 2 + 2 * static_cast<int>(mi), cw = cm + 1;
        gp << (b ? ", " : "") << "'" << dat.string() << "' index " << b << " using 1:" << cm
           << " with linespoints lw 2 lc " << b + 1 << " title '" << names[b] << ": median', '" << dat.string()
           << "' index " << b << " using 1:" << cw << " with linespoints dt 2 lc " << b + 1 << " title '"
           << names[b] << ": worst'";
      }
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
  const std::optional<agent::Scenario> loaded = load_or_report(o.scenario);
  if (!loaded) return process::kExitBadInput;
  const agent::Scenario& base = *loaded;
  std::vector<Run> runs;
  for (bool cons : o.consensus)
    for (bool comp : o.compensation)
      for (double d : o.delay_ms)
        for (double j : o.jitter_ms)
          for (double l : o.loss)
            for (int s = 1; s <= o.seeds; ++s) runs.push_back(Run{d, j, l, cons, comp, s});
  // Check every variant before flying any: a bad grid runs nothing.
  for (const Run& r : runs) {
    try {
      (void)variant(base, r, o.mean_burst);
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: the grid point delay " << r.delay_ms << " ms, jitter " << r.jitter_ms << " ms, loss "
                << r.loss << ": " << e.what() << "\n";
      return process::kExitBadInput;
    }
  }
  const fs::path dir = o.out.empty() ? fs::path("runs") / ("sweep-" + base.name) : fs::path(o.out);
  fs::create_directories(dir / "rows");
  const bool tty = isatty(STDERR_FILENO) && !o.quiet;
  const auto t0 = std::chrono::steady_clock::now();
  std::map<pid_t, size_t> running;
  size_t next = 0, done = 0, crashed = 0;
  auto report = [&](bool final) {
    if (o.quiet) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta = done ? el / static_cast<double>(done) * static_cast<double>(runs.size() - done) : 0.0;
    if (tty || final || (done * 10 / runs.size()) != ((done - 1) * 10 / runs.size()))
      std::fprintf(stderr, "%ssweep: %zu/%zu runs (%.0f%%), %.0f s, ETA %.0f s%s", tty ? "\r" : "", done, runs.size(),
                   100.0 * static_cast<double>(done) / static_cast<double>(runs.size()), el, eta, tty && !final ? "" : "\n");
  };
  while (done < runs.size()) {
    if (process::stop_requested()) {
      for (const auto& [pid, i] : running) kill(pid, SIGTERM);
      while (wait(nullptr) > 0) {
      }
      std::cerr << "\nsweep: interrupted after " << done << " of " << runs.size() << " runs\n";
      return process::kExitInterrupted;
    }
    while (next < runs.size() && running.size() < static_cast<size_t>(o.jobs)) {
      const pid_t pid = fork();
      if (pid < 0) {
        std::cerr << "error: fork failed\n";
        return process::kExitError;
      }
      if (pid == 0) {
        const Run& r = runs[next];
        const monitor::Summary s = sim::run(variant(base, r, o.mean_burst), nullptr);
        std::ofstream f(dir / "rows" / (std::to_string(next) + ".csv"));
        f << row(r, o.mean_burst, s) << "\n";
        f.close();
        _exit(f ? 0 : 3);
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
  // Collect the rows in grid order.
  std::ofstream csv(dir / "sweep.csv");
  csv << kColumns << "\n";
  std::vector<std::vector<double>> values(runs.size());
  int failing = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    std::ifstream f(dir / "rows" / (std::to_string(i) + ".csv"));
    std::string line;
    if (!std::getline(f, line)) continue;
    csv << line << "\n";
    std::stringstream ss(line);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    cells.resize(15);
    failing += cells[7] != "1";
    for (size_t c = 8; c < 15; ++c) values[i].push_back(cells[c].empty() ? NAN : std::stod(cells[c]));
  }
  csv.close();
  fs::remove_all(dir / "rows");
  const std::vector<std::string> pngs = draw(dir, base, runs, values, o.quiet);
  std::ofstream html(dir / "index.html");
  html << "<!doctype html><meta charset='utf-8'><title>sweep " << base.name << "</title><h1>Sweep: " << base.name
       << "</h1><p>" << runs.size() << " runs (" << failing << " failing their criteria, " << crashed
       << " crashed); one row per run in <a href='sweep.csv'>sweep.csv</a>; mean burst " << o.mean_burst
       << " samples; medians solid, worst over " << o.seeds << " seeds dashed.</p>\n";
  for (const std::string& p : pngs) html << "<p><img src='" << p << "' alt='" << p << "'></p>\n";
  if (!o.quiet)
    std::cout << "sweep " << base.name << ": " << runs.size() << " runs, " << failing << " failing their criteria, "
              << crashed << " crashed; " << (dir / "sweep.csv").string() << ", " << (dir / "index.html").string() << "\n";
  if (crashed) return process::kExitError;
  return failing ? process::kExitFail : 0;
}

}  // namespace skein::cli
