// Scenario loading: strict validation, one clear error naming file, line and key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "skein/config/loader.hpp"
#include "skein/mission/completion.hpp"

using skein::config::parse_scenario;
using skein::config::ScenarioError;

namespace {

const char* kBase = R"(name: t
duration_s: 10
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
formation:
  initial: tri
  patterns:
    tri: {1: [-3, 3, 0], 2: [-3, -3, 0]}
path:
  waypoints_m: [[0, 0], [50, 0]]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

// Expects an error whose message names the file and line and contains every fragment.
void expect_error(const std::string& yaml, int line, std::initializer_list<const char*> fragments) {
  try {
    parse_scenario(yaml, "case.yaml");
    ADD_FAILURE() << "no error for:\n" << yaml;
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    if (line > 0) {
      EXPECT_NE(msg.find("case.yaml:" + std::to_string(line) + ":"), std::string::npos) << msg;
    }
    for (const char* f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

}  // namespace

TEST(Scenario, BaseParsesWithDerivedDefaults) {
  const auto sc = parse_scenario(kBase, "case.yaml");
  EXPECT_EQ(sc.vehicles.size(), 3u);
  EXPECT_EQ(sc.leader_id(), 0);
  // Followers without a position start on their slot.
  EXPECT_LT((sc.spec(1).initial_position_m - Eigen::Vector3d(-3, 3, 10)).norm(), 1e-12);
  EXPECT_NEAR(sc.path.default_turn_radius_m, sc.derived_turn_radius_m(), 1e-12);
  EXPECT_NE(sc.hash, 0u);
  EXPECT_NE(sc.hash, parse_scenario(std::string(kBase) + "# changed\n", "x").hash);
}

TEST(Scenario, UnknownKeyNamesFileLineAndKey) {
  expect_error(replace(kBase, "duration_s: 10", "duration_s: 10\ndurration_s: 5"), 3,
               {"durration_s", "unknown key (did you mean 'duration_s'?)"});
  // A misspelt required key is named where it is written, not as a missing one at 1:1.
  expect_error(replace(kBase, "duration_s: 10", "durration_s: 10"), 2,
               {"durration_s", "unknown key (did you mean 'duration_s'?); duration_s is required"});
  expect_error(replace(kBase, "  waypoints_m:", "  speed: 3\n  waypoints_m:"), 12, {"path.speed", "unknown key"});
}

TEST(Scenario, WrongTypeIsAnError) {
  expect_error(replace(kBase, "duration_s: 10", "duration_s: ten"), 2, {"duration_s", "number"});
  expect_error(replace(kBase, "role: leader", "role: boss"), 4, {"role", "leader or follower"});
  expect_error(replace(kBase, "position_m: [0, 0, 10]", "position_m: [0, 10]"), 4, {"position_m", "3 numbers"});
  expect_error(replace(kBase, "duration_s: 10", "duration_s: 10\ndds: {naming: ros}"), 3,
               {"dds.naming", "expected skein or ros2, got 'ros'"});
  EXPECT_FALSE(parse_scenario(kBase, "case.yaml").ros2_naming);
  EXPECT_TRUE(parse_scenario(replace(kBase, "duration_s: 10", "duration_s: 10\ndds: {naming: ros2}"), "x").ros2_naming);
}

// A state period that follows the channel goes no shorter than the fixed one and, with
// the safety filter on, no longer than the age its neighbours' filters trust.
TEST(Scenario, TheLongestStatePeriodIsBoundedByTheFixedOneAndTheFiltersAge) {
  const auto with = [](const char* dds) { return replace(kBase, "duration_s: 10", std::string("duration_s: 10\ndds: ") + dds); };
  EXPECT_EQ(parse_scenario(with("{state_period_steps: 2, max_state_period_steps: 8}"), "x").max_state_period_steps, 8);
  EXPECT_EQ(parse_scenario(kBase, "x").max_state_period_steps, 0);  // fixed
  expect_error(with("{state_period_steps: 4, max_state_period_steps: 2}"), 0,
               {"dds.max_state_period_steps", "at least dds.state_period_steps (4)"});
  expect_error(with("{max_state_period_steps: 30}"), 0, {"dds.max_state_period_steps", "exceed safety.max_age_s"});
  EXPECT_NO_THROW(parse_scenario(replace(with("{max_state_period_steps: 30}"), "duration_s: 10",
                                         "duration_s: 10\nsafety: {enabled: false}"), "x"));
}

TEST(Scenario, MissingVehicleInAPatternIsAnError) {
  expect_error(replace(kBase, "tri: {1: [-3, 3, 0], 2: [-3, -3, 0]}", "tri: {1: [-3, 3, 0]}"), 10,
               {"formation.patterns.tri", "no offset for follower 2"});
  expect_error(replace(kBase, "2: [-3, -3, 0]}", "2: [-3, -3, 0], 7: [-6, 0, 0]}"), 10, {"7 is not a follower"});
}

TEST(Scenario, LeaderlessSwarmIsAnError) {
  expect_error(replace(kBase, "role: leader, position_m: [0, 0, 10]", "role: follower, position_m: [0, 0, 10]"), 0,
               {"no leader"});
}

TEST(Scenario, NonPositiveTimeStepIsAnError) {
  expect_error(replace(kBase, "duration_s: 10", "duration_s: 10\ntiming: {control_dt_s: 0}"), 3,
               {"timing.control_dt_s"});
  expect_error(replace(kBase, "duration_s: 10", "duration_s: 10\ntiming: {plant_dt_s: 0.003}"), 3,
               {"timing.plant_dt_s", "divide"});
}

TEST(Scenario, NanIsAnError) {
  expect_error(replace(kBase, "position_m: [0, 0, 10]", "position_m: [0, .nan, 10]"), 4, {"position_m[1]", "finite"});
  expect_error(replace(kBase, "duration_s: 10", "duration_s: .inf"), 2, {"duration_s", "finite"});
}

TEST(Scenario, TwoFollowersOnOneSlotIsAnError) {
  expect_error(replace(kBase, "2: [-3, -3, 0]", "2: [-3, 3, 0]"), 10, {"share a slot"});
  // Independent errors are all reported, each on its line, in the order they are read: a
  // value out of range is read on as the nearest one inside, an unknown key is passed over;
  // the checks across keys (a shared slot) wait until those are fixed.
  const std::string several = replace(replace(replace(kBase, "2: [-3, -3, 0]", "2: [-3, 3, 0]"), "duration_s: 10",
                                              "duration_s: 1e9"), "  waypoints_m:", "  sped: 3\n  waypoints_m:");
  expect_error(several, 2, {"case.yaml:2:13: duration_s: value 1e+09 outside (0, 3600]",
                            "\nerror: case.yaml:12:3: path.sped: unknown key"});
  try {
    parse_scenario(several, "case.yaml");
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).find("share a slot"), std::string::npos) << e.what();
  }
  expect_error(replace(several, "duration_s: 1e9", "duration_s: 10"), 12, {"path.sped: unknown key"});
}

// Wrong types and unknown choices are reported together with everything else the file
// holds (each key left at its default meanwhile), with a hint where the mistake is common:
// a unit left off a key, a bursty loss written as a mapping of loss.
TEST(Scenario, EveryWrongTypeAndChoiceIsReportedAtOnce) {
  const std::string bad = std::string(kBase) +
                          "controller:\n  horizon_steps: abc\n  reference_mode: trajectry\n  election: maybe\n"
                          "network:\n  delay: 200\n  loss: {rate: 0.3, burst: 5}\n  jitter: gauss\n";
  expect_error(bad, 0,
               {"case.yaml:14:18: controller.horizon_steps: expected an integer, got 'abc'",
                "controller.election: expected true or false",
                "controller.reference_mode: expected per_follower or trajectory, got 'trajectry'",
                "network.delay: unknown key (did you mean 'delay_ms'?)",
                "network.loss: expected a number (the fraction of samples lost); bursty loss is written bursty:",
                "network.jitter: expected uniform or normal, got 'gauss'"});
}

TEST(Scenario, OtherSemanticErrors) {
  expect_error(replace(kBase, "  - {id: 2, role: follower}", "  - {id: 1, role: follower}"), 0, {"appears twice"});
  expect_error(replace(kBase, "initial: tri", "initial: square"), 7, {"formation", "unknown formation pattern"});
  expect_error(replace(kBase, "name: t\n", ""), 1, {"name", "missing"});
  expect_error("name: [unclosed\n", 0, {"YAML syntax"});
}

TEST(Scenario, ShippedScenariosAllLoad) {
  const std::string dir = std::string(SKEIN_SOURCE_DIR) + "/scenarios/";
  for (const char* f : {"square_straight", "square_turns", "square_circuit", "triangle_straight", "triangle_turns",
                        "triangle_circuit", "altitude_tracking", "comprehensive", "ring12_circuit"}) {
    EXPECT_NO_THROW(skein::config::load_scenario(dir + f + ".yaml")) << f;
  }
}

// The command line: a bad scenario gives exit status 2 and runs nothing.
TEST(Cli, BadScenarioExitsTwoAndWritesNothing) {
  const std::string bin = std::string(SKEIN_BINARY_DIR) + "/bin/skein";
  const std::string dir = ::testing::TempDir() + "skein_cli_bad";
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  std::ofstream(dir + "/bad.yaml") << replace(kBase, "duration_s: 10", "duration_s: -1");
  int rc = std::system((bin + " validate " + dir + "/bad.yaml 2>/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  rc = std::system((bin + " sim " + dir + "/bad.yaml --out " + dir + "/out 2>/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_NE(std::system(("test -e " + dir + "/out").c_str()), 0) << "a bad scenario created outputs";
  rc = std::system((bin + " --help >/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 0);
}

// Completion is one function of the scenario: completing a loaded scenario again changes
// nothing, and a variant made in code (as skein sweep makes them) completes to the scenario
// the same change written in the file loads to.
TEST(Completion, IsIdempotentAndAVariantEqualsTheFileThatWritesIt) {
  std::ifstream f(std::string(SKEIN_SOURCE_DIR) + "/scenarios/square_turns.yaml");
  const std::string turns((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  ASSERT_EQ(turns.find("atmosphere"), std::string::npos);
  const skein::Scenario calm = parse_scenario(turns, "calm.yaml");
  skein::Scenario again = calm;
  skein::complete(&again);
  EXPECT_EQ(again.path.turn_radius_m.size(), calm.path.turn_radius_m.size());
  for (size_t i = 0; i < calm.path.turn_radius_m.size(); ++i)
    EXPECT_TRUE(again.path.turn_radius_m[i] == calm.path.turn_radius_m[i] ||
                (std::isnan(again.path.turn_radius_m[i]) && std::isnan(calm.path.turn_radius_m[i])));
  EXPECT_EQ(again.path.default_turn_radius_m, calm.path.default_turn_radius_m);
  for (size_t i = 0; i < calm.vehicles.size(); ++i)
    EXPECT_EQ(again.vehicles[i].initial_position_m, calm.vehicles[i].initial_position_m);

  // In a 3.6 m/s wind along x some turns must widen; the variant re-derives them.
  const skein::Scenario windy_file = parse_scenario(turns + "atmosphere: {wind_mps: [3.6, 0, 0]}\n", "windy.yaml");
  skein::Scenario windy = calm;
  windy.atmosphere.wind_W_mps = Eigen::Vector3d(3.6, 0, 0);
  skein::complete(&windy);
  bool widened = false;
  for (size_t i = 0; i < calm.path.turn_radius_m.size(); ++i) {
    const double a = windy.path.turn_radius_m[i], b = windy_file.path.turn_radius_m[i];
    EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << "waypoint " << i << ": " << a << " vs " << b;
    widened |= std::isfinite(a) && !std::isfinite(calm.path.turn_radius_m[i]);
  }
  EXPECT_TRUE(widened) << "no turn widened in the wind: the case does not test the derivation";
}

// The filter's rest spacing: radius and buffer where plans carry the links' age, more where
// they do not (safety.hpp at rest: D + r + sigma^2 / 2 alpha_b, in closed form here).
TEST(Scenario, SlotsTheFilterCannotHoldAtRestAreRefusedNamingTheSpacingAndWhy) {
  const std::string block = replace(kBase, "tri: {1: [-3, 3, 0], 2: [-3, -3, 0]}", "tri: {1: [0, 1.2, 0], 2: [0, 2.4, 0]}");
  EXPECT_NO_THROW(parse_scenario(block, "case.yaml"));
  const auto delayed = parse_scenario(block + "network: {delay_ms: 200}\n", "case.yaml");
  EXPECT_DOUBLE_EQ(delayed.filter_rest_spacing_m(), delayed.safety.radius_m + delayed.safety.buffer_m);
  // Without plans, a neighbour 0.2 s stale: alpha = g tan 20 deg, r = alpha tau^2 / 2,
  // sigma = alpha tau, alpha_b = alpha / 2.
  const double alpha = 9.81 * std::tan(20.0 * M_PI / 180.0), tau = 0.2;
  const double rest = 1.15 + 0.5 * alpha * tau * tau + alpha * alpha * tau * tau / alpha;
  expect_error(block + "network: {delay_ms: 200}\nsafety: {intent: false}\n", 0,
               {"are 1.2 m apart, inside the 1.36 m", "safety.intent is off", "0.2 s stale"});
  const auto judged = parse_scenario(replace(block, "{1: [0, 1.2, 0], 2: [0, 2.4, 0]}", "{1: [0, 3, 0], 2: [0, 6, 0]}") +
                                         "network: {delay_ms: 200}\nsafety: {intent: false}\n", "case.yaml");
  EXPECT_NEAR(judged.filter_rest_spacing_m(), rest, 1e-3 * rest);
  // Links older than plans are relied on: the same, named.
  expect_error(block + "network: {delay_ms: 2100}\n", 0, {"links older than safety.intent_max_age_s carry no plans"});
}
