#include "skein/process/shell.hpp"

#include <exception>

#include "skein/config/loader.hpp"
#include "skein/process/process.hpp"

namespace skein::process {

std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // prints the help, 0
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints CLI11's message
    return kExitBadInput;
  }
  return std::nullopt;
}

std::optional<agent::Scenario> load_scenario_or_log(const std::string& path) {
  try {
    return config::load_scenario(path);
  } catch (const config::ScenarioError& e) {
    log("error: %s", e.what());
    return std::nullopt;
  }
}

int run_guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    log("error: %s", e.what());
    return kExitError;
  }
}

}  // namespace skein::process
