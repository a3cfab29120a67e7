// Every key a scenario file may hold: its type and its accepted range (plausible values for
// a small multirotor and its flight), the one table the loader checks values against and
// docs/scenario-schema.md is generated from (`skein schema`). A key inside a list is named
// with [] for the index (vehicles[].id); * stands for a name or id the file chooses
// (formation.patterns.*.*). Cross-key rules (times inside the flight, ids that exist,
// criteria that can pass and fail) are Scenario::validate's.
#pragma once

#include <string>
#include <vector>

namespace skein::config {

enum class KeyType { Number, Integer, Bool, String, Numbers, Integers, Section };

struct KeySpec {
  std::string key;
  KeyType type = KeyType::Number;
  double lo = 0.0, hi = 0.0;       // numbers and integers (each element of a list)
  bool lo_open = false, hi_open = false;
  std::string note;                // units are in the key's name; what else a reader needs

  bool ranged() const;
  bool accepts(double v) const;
  /// "[lo, hi]", "(lo, hi]", ...; empty when not ranged.
  std::string range_text() const;
};

const std::vector<KeySpec>& scenario_schema();
/// The key as the table names it: list indices dropped (vehicles[2].id -> vehicles[].id).
std::string schema_key(const std::string& path);
/// The table's entry for a key path (indices allowed); nullptr when the table has none.
const KeySpec* find_key_spec(const std::string& path);
/// The table as Markdown (docs/scenario-schema.md).
std::string schema_markdown();

}  // namespace skein::config
