// The skeleton every skein process shell shares (skein, skein-agent, skein-monitor,
// skein-netem):
//   parse the command line      --help: exit 0; a usage error: CLI11's message, exit 2
//   (load the scenario          config/loader.hpp, load_scenario_or_log: a bad file is
//                               "error: file:line:col: key: what", exit 2)
//   run guarded                 an exception escaping the program: "error: ...", exit 3
// so that every program means the same by its exit status (process.hpp).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>


namespace skein::process {

/// Parses argv into app, after naming an unknown subcommand or option (with the closest
/// known one) before CLI11 could report it as a missing required one. Adds --version.
/// Returns the exit status when the program must stop now (0 after --help or --version,
/// kExitBadInput on a usage error, with the offending token), nullopt to go on.
std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv);

/// "skein 0.6.0 (git <revision the build was configured at>)".
std::string version();

/// What made a run, for its summary.json ("run"): program, version, command line (argv
/// joined, each argument quoted when it needs it), host, start time (UTC, ISO 8601), pid.
nlohmann::json provenance(const std::string& program, int argc, char** argv);

/// A number option's check: finite (no NaN, no inf) and inside [lo, hi] ((lo, hi] when
/// lo_open).
CLI::Validator finite_in(double lo, double hi, bool lo_open = false);

/// Runs body; an exception escaping it is logged and becomes kExitError.
int run_guarded(const std::function<int()>& body);

}  // namespace skein::process
