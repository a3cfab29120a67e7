// The scenario schema's range table: for every ranged key that is not inside a list, its
// bounds (or, open, just inside them) pass the range check and just outside is refused with
// "file:line:col: key: value V outside [lo, hi]"; the docs table is the generated one; every
// key the shipped scenarios use has an entry (the loader would throw otherwise).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "skein/config/loader.hpp"
#include "skein/mission/keys.hpp"

using namespace skein;

namespace {

const char* kBase = R"(name: base
duration_s: 60
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
formation:
  initial: one
  patterns:
    one: {1: [-3, 0, 0]}
path:
  waypoints_m: [[0, 0], [100, 0]]
)";

/// Keys whose section needs a companion to reach the check (written beside the key).
std::string companion(const std::string& key) {
  if (key.find("bursty.loss") != std::string::npos && key.find("loss_") == std::string::npos) return "mean_burst";
  if (key.find("bursty.mean_burst") != std::string::npos) return "loss";
  if (key == "atmosphere.turbulence.height_m" || key == "atmosphere.turbulence.advection_speed_mps") return "preset";
  return "";
}

/// kBase with the scalar `key` (a dotted path of mappings) set to v; "" when the key cannot
/// be written that way.
std::string with(const std::string& key, const std::string& v) {
  YAML::Node root = YAML::Load(kBase);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  YAML::Node n;
  n.reset(root);  // (yaml-cpp: `=` would assign into the node, reset() rebinds)
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!n[parts[i]]) n[parts[i]] = YAML::Node(YAML::NodeType::Map);
    n.reset(n[parts[i]]);
  }
  n[parts.back()] = YAML::Load(v);
  const std::string c = companion(key);
  if (!c.empty()) n[c] = YAML::Load(c == "loss" ? "0.1" : c == "preset" ? "light" : "2");
  YAML::Emitter e;
  e << root;
  return e.c_str();
}

std::string text(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string error_of(const std::string& yaml) {
  try {
    (void)config::parse_scenario(yaml, "s.yaml");
    return "";
  } catch (const config::ScenarioError& e) {
    return e.what();
  }
}

}  // namespace

TEST(Schema, EachKeysBoundsPassAndJustOutsideIsRefusedWithItsRange) {
  int checked = 0;
  for (const KeySpec& k : scenario_schema()) {
    if (!(k.type == KeyType::Number || k.type == KeyType::Integer)) continue;
    if (k.key.find('[') != std::string::npos || k.key.find('*') != std::string::npos) continue;
    const bool integer = k.type == KeyType::Integer;
    const double step_lo = integer ? 1.0 : std::max(1e-9, 1e-6 * std::abs(k.lo));
    const double step_hi = integer ? 1.0 : std::max(1e-9, 1e-6 * std::abs(k.hi));
    const double in_lo = k.lo_open ? k.lo + step_lo : k.lo, out_lo = k.lo_open ? k.lo : k.lo - step_lo;
    const double in_hi = k.hi_open ? k.hi - step_hi : k.hi, out_hi = k.hi_open ? k.hi : k.hi + step_hi;
    const std::string range_error = k.key + ": value ";
    for (double v : {in_lo, in_hi}) {
      const std::string e = error_of(with(k.key, text(v)));
      EXPECT_EQ(e.find(range_error), std::string::npos) << k.key << " = " << text(v) << " is inside " << k.range_text()
                                                        << ": " << e;
    }
    for (double v : {out_lo, out_hi}) {
      const std::string e = error_of(with(k.key, text(v)));
      EXPECT_NE(e.find(k.key + ": value"), std::string::npos) << k.key << " = " << text(v) << ": " << e;
      EXPECT_NE(e.find("outside " + k.range_text()), std::string::npos) << k.key << ": " << e;
      EXPECT_EQ(e.rfind("s.yaml:", 0), 0u) << "file:line:col first: " << e;
    }
    ++checked;
  }
  EXPECT_GE(checked, 90);
}

// The table's range lies inside each algorithm's own domain: a key at either end of its
// range (one key changed from a valid scenario) is never refused by a rule about that key
// alone. A rule across keys (it names another key: hover_timeout_s > reference_timeout_s)
// may still refuse it.
TEST(Schema, EveryKeysRangeIsInsideWhatItsAlgorithmAccepts) {
  std::vector<std::string> names;
  for (const KeySpec& k : scenario_schema()) names.push_back(k.name());
  int checked = 0;
  for (const KeySpec& k : scenario_schema()) {
    if (!k.field || !(k.type == KeyType::Number || k.type == KeyType::Integer)) continue;
    const bool integer = k.type == KeyType::Integer;
    const double in_lo = k.lo_open ? k.lo + (integer ? 1.0 : std::max(1e-9, 1e-6 * std::abs(k.lo))) : k.lo;
    const double in_hi = k.hi_open ? k.hi - (integer ? 1.0 : std::max(1e-9, 1e-6 * std::abs(k.hi))) : k.hi;
    for (double v : {in_lo, in_hi}) {
      const std::string e = error_of(with(k.key, text(v)));
      const auto at = e.find(k.key + ": ");
      if (at == std::string::npos) continue;
      const std::string rule = e.substr(at + k.key.size() + 2);
      bool across = false;
      for (const std::string& n : names) across |= n != k.name() && n.size() > 3 && rule.find(n) != std::string::npos;
      EXPECT_TRUE(across) << k.key << " = " << text(v) << " is inside " << k.range_text() << " but refused: " << e;
    }
    ++checked;
  }
  EXPECT_GE(checked, 90);
}

// A scenario made in code is held to the same ranges as a file (Scenario::validate).
TEST(Schema, ACodeMadeScenarioOutsideAKeysRangeIsRefusedNamingTheKey) {
  Scenario sc = config::parse_scenario(kBase, "s.yaml");
  sc.controller.horizon_steps = 1000;
  try {
    sc.validate();
    FAIL() << "horizon_steps 1000 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "controller.horizon_steps: value 1000 outside [5, 500] (an integer)");
  }
  sc = config::parse_scenario(kBase, "s.yaml");
  sc.avoidance.tie_angle_rad = 46.0 * M_PI / 180.0;
  EXPECT_THROW(sc.validate(), std::invalid_argument);
  sc.avoidance.tie_angle_rad = 45.0 * M_PI / 180.0;  // the bound itself, written in degrees
  EXPECT_NO_THROW(sc.validate());
}

TEST(Schema, TheDocsTableIsTheGeneratedOne) {
  std::ifstream in(std::string(SKEIN_SOURCE_DIR) + "/docs/scenario-schema.md");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find(schema_markdown()), std::string::npos)
      << "docs/scenario-schema.md is out of date: regenerate its table with `skein schema`";
}

TEST(Schema, KeysInsideListsAndNamedOnesAreFound) {
  EXPECT_EQ(schema_key("vehicles[12].position_m"), "vehicles[].position_m");
  EXPECT_EQ(schema_key("network.links[0].from[3]"), "network.links[].from[]");
  EXPECT_NE(find_key_spec("network.links[2].bursty.loss_bad"), nullptr);
  EXPECT_EQ(find_key_spec("controller.no_such_key"), nullptr);
}

TEST(Schema, ALeaderAloneNeedsNoFormation) {
  const std::string solo = R"(name: solo
duration_s: 20
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
path:
  waypoints_m: [[0, 0], [20, 0]]
)";
  EXPECT_EQ(error_of(solo), "");
}
