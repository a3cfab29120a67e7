// skein: the command-line front end.
//   skein validate SCENARIO...     check scenario files, run nothing
//   skein sim SCENARIO [--out DIR] run every vehicle in one process, deterministically
// Exit status: 0 pass, 1 a pass criterion failed, 2 bad input (scenario, usage), 3 error.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "skein/config/loader.hpp"
#include "skein/sim/sim.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kExitFail = 1, kExitBadInput = 2, kExitError = 3;

int cmd_validate(const std::vector<std::string>& files) {
  int status = 0;
  for (const auto& f : files) {
    try {
      const auto sc = skein::config::load_scenario(f);
      std::cout << f << ": ok (" << sc.name << ", " << sc.vehicles.size() << " vehicles, "
                << sc.duration_s << " s)\n";
    } catch (const skein::config::ScenarioError& e) {
      std::cerr << "error: " << e.what() << "\n";
      status = kExitBadInput;
    }
  }
  return status;
}

int cmd_sim(const std::string& file, std::string out, bool quiet) {
  skein::agent::Scenario sc;
  try {
    sc = skein::config::load_scenario(file);
  } catch (const skein::config::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (out.empty()) out = "runs/" + sc.name;
  fs::create_directories(out);
  const fs::path csv_path = fs::path(out) / "timeseries.csv";
  std::ofstream csv(csv_path, std::ios::binary);
  if (!csv) {
    std::cerr << "error: cannot write " << csv_path << "\n";
    return kExitError;
  }
  const bool tty = isatty(STDERR_FILENO) && !quiet;
  auto progress = [&](std::int64_t k, std::int64_t n) {
    if (!tty) return;
    std::fprintf(stderr, "\r%s: %5.1f%% (t = %.1f s)", sc.name.c_str(), 100.0 * static_cast<double>(k) / static_cast<double>(n),
                 static_cast<double>(k) * sc.control_dt_s);
    if (k == n) std::fputc('\n', stderr);
  };
  const skein::monitor::Summary s = skein::sim::run(sc, &csv, progress);
  csv.close();
  std::ofstream(fs::path(out) / "summary.json") << s.to_json();
  if (!quiet) {
    std::cout << s.to_text();
    std::cout << "outputs: " << csv_path.string() << ", " << (fs::path(out) / "summary.json").string() << "\n";
  }
  return s.pass ? 0 : kExitFail;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein: a distributed quadrotor formation (leader MPC/LQT, follower consensus + MPC)"};
  app.require_subcommand(1);
  app.footer("Exit status: 0 pass, 1 a pass criterion failed, 2 bad input, 3 runtime error.");

  std::vector<std::string> files;
  auto* validate = app.add_subcommand("validate", "Check scenario files without running them");
  validate->add_option("SCENARIO", files, "Scenario YAML files")->required()->check(CLI::ExistingFile);

  std::string scenario, out;
  bool quiet = false;
  auto* sim = app.add_subcommand("sim", "Run a scenario with every vehicle in one process");
  sim->add_option("SCENARIO", scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  sim->add_option("--out", out, "Output folder (default runs/<scenario name>)");
  sim->add_flag("-q,--quiet", quiet, "Print nothing but errors");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }
  try {
    if (*validate) return cmd_validate(files);
    if (*sim) return cmd_sim(scenario, out, quiet);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitBadInput;
}
