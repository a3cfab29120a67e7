// The one place that parses scenario YAML. Strict: an unknown key, a wrong type, a missing
// required key or a non-finite number is an error naming the file, line, column and key;
// semantic checks (Scenario::validate) are mapped back to the offending key's line.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "skein/mission/scenario.hpp"

namespace skein::config {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The largest scenario file read.
constexpr std::uintmax_t kMaxScenarioBytes = 1 << 20;

/// Reads (a regular file of at most kMaxScenarioBytes), parses and validates a scenario
/// file; throws ScenarioError.
skein::Scenario load_scenario(const std::string& path);
/// The same for YAML text (name is used in messages).
skein::Scenario parse_scenario(const std::string& yaml_text, const std::string& name);

/// load_scenario for a process shell: logs why the file cannot be flown (file, line, column,
/// key) and returns nullopt instead of throwing.
std::optional<skein::Scenario> load_scenario_or_log(const std::string& path);

/// FNV-1a 64-bit hash of bytes.
std::uint64_t fnv1a64(const std::string& bytes);

}  // namespace skein::config
