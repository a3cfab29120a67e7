// Every key a scenario file may hold, declared once: its type, its accepted range (plausible
// values for a small multirotor and its flight), its note, and, for a key that sets one
// member of the Scenario, that member. From this one table
//   - the loader checks every value it reads, and reads every key bound to a member,
//   - Scenario::validate checks every bound member of a scenario however it was made,
//   - `skein schema` prints it, with each bound key's default read from a default Scenario,
//   - docs/scenario-schema.md holds that print (tests/test_schema.cpp keeps it current).
// A key inside a list is named with [] for the index (vehicles[].id); * stands for a name
// or id the file chooses (formation.patterns.*.*). The rules across keys (times inside the
// flight, ids that exist, criteria that can pass and fail) are Scenario::validate's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "skein/mission/scenario.hpp"

namespace skein {

enum class KeyType { Number, Integer, Bool, String, Numbers, Integers, Section };

/// The Scenario member a key sets (none: the loader reads the key in its own code).
using KeyField = std::variant<std::monostate, double*, int*, bool*, std::uint64_t*, std::optional<double>*,
                              Eigen::Vector3d*>;

struct KeySpec {
  std::string key;
  KeyType type = KeyType::Number;
  double lo = 0.0, hi = 0.0;       // numbers and integers (each element of a list)
  bool lo_open = false, hi_open = false;
  std::string note;                // units are in the key's name; what else a reader needs
  KeyField (*field)(Scenario&) = nullptr;  // the member the key sets, if one
  double scale = 1.0;              // stored value = written value * scale (degrees -> radians)

  bool ranged() const;
  /// v inside the range; unit: v is in the stored unit (the bounds times scale).
  bool accepts(double v, double unit = 1.0) const;
  /// "[lo, hi]", "(lo, hi]", ...; empty when not ranged.
  std::string range_text() const;
  /// The member's value in a default Scenario, as the file would write it; "" when unbound.
  std::string default_text() const;
  /// The last name of the key (controller.horizon_steps -> horizon_steps).
  std::string name() const;
  /// The key's mapping (controller.horizon_steps -> controller; "" at the top).
  std::string parent() const;
};

const std::vector<KeySpec>& scenario_schema();
/// The key as the table names it: list indices dropped (vehicles[2].id -> vehicles[].id).
std::string schema_key(const std::string& path);
/// The table's entry for a key path (indices allowed); nullptr when the table has none.
const KeySpec* find_key_spec(const std::string& path);
/// The table as Markdown (docs/scenario-schema.md).
std::string schema_markdown();
/// Every bound member of sc inside its key's range; throws std::invalid_argument
/// "key: value V outside [lo, hi]" for the first that is not.
void check_key_ranges(const Scenario& sc);

}  // namespace skein
