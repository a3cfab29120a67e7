// The avoidance scenarios (scenarios/avoidance/), each flown in `skein sim` three ways:
// with neither the line-of-sight strategy nor the safety filter the crossing followers
// come closer than the safe radius (the case is a real threat); with the filter alone,
// and with both, the minimum separation stays at or above the safe radius; with both,
// every mover reaches its new slot, the formation error is back at its level-flight
// ceiling (steady-state criterion, 5 s after the swap) and the summary counts the
// activations.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "skein/config/loader.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {
struct Case {
  const char* file;
  std::vector<int> movers;  // the followers that change slots
};
class AvoidanceScenario : public ::testing::TestWithParam<Case> {};

monitor::Summary fly(const std::string& file, bool filter_only = false) {
  skein::Scenario sc = config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/avoidance/" + file);
  if (filter_only) sc.safety.enabled = true;
  return sim::run(sc, nullptr);
}
}  // namespace

TEST_P(AvoidanceScenario, WithoutProtectionTheyCollideWithTheFilterOrBothTheyKeepTheSafeRadius) {
  const Case c = GetParam();
  const skein::Scenario sc = config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/avoidance/" + c.file + ".yaml");
  const double safe = sc.avoidance.safe_radius_m;
  ASSERT_TRUE(sc.avoidance.enabled);

  const monitor::Summary off = fly(std::string(c.file) + "_off.yaml");
  EXPECT_LT(off.min_separation_m, safe) << "without avoidance the case must be a real threat";
  for (const auto& a : off.avoidance) EXPECT_EQ(a.activations, 0);
  for (const auto& f : off.safety) EXPECT_EQ(f.active_s, 0.0);

  const monitor::Summary filtered = fly(std::string(c.file) + "_off.yaml", true);
  EXPECT_GE(filtered.min_separation_m, safe) << "the safety filter alone keeps the safe radius";
  double active_s = 0.0;
  for (const auto& f : filtered.safety) active_s += f.active_s;
  EXPECT_GT(active_s, 0.0) << "and it acted to do so";

  const monitor::Summary on = fly(std::string(c.file) + ".yaml");
  EXPECT_GE(on.min_separation_m, safe);
  EXPECT_TRUE(on.pass) << on.to_text();
  ASSERT_TRUE(std::isfinite(on.steady_rms_formation_error_m)) << "no steady window after the swap";
  for (const auto& f : on.followers) EXPECT_LE(f.steady_rms_m, 0.01) << "follower " << f.id << " is not on its new slot";
  for (int id : c.movers) {
    const auto it = std::find_if(on.avoidance.begin(), on.avoidance.end(), [&](const auto& a) { return a.id == id; });
    ASSERT_NE(it, on.avoidance.end());
    EXPECT_GE(it->activations, 1) << "follower " << id << " never avoided";
    EXPECT_GT(it->time_s, 0.2);
    EXPECT_LT(it->time_s, 10.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, AvoidanceScenario,
                         ::testing::Values(Case{"headon", {1, 2}}, Case{"crossing", {1, 2}}, Case{"turn", {1, 2}},
                                           Case{"four_swap", {1, 2, 3, 4}}),
                         [](const auto& p) { return std::string(p.param.file); });

namespace {
skein::Scenario shipped(const std::string& file) {
  return config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/" + file);
}
/// Both NaN (no such window), or within tol of each other.
bool same_within(double a, double b, double tol) {
  return (std::isnan(a) && std::isnan(b)) || std::abs(a - b) <= tol;
}
}  // namespace

// A 2 x 3 block at 1.2 m, 5 cm beyond the filter's radius and buffer: every pair would be
// judged and braked in the turns. Relying on the plans every vehicle publishes, the filter
// never acts and the flight is the one without it; without the plans it fails its turns.
TEST(SafetyCost, ATightBlockFliesAsWithoutTheFilterByRelyingOnPlans) {
  skein::Scenario sc = shipped("block_turns.yaml");
  const monitor::Summary on = sim::run(sc, nullptr);
  EXPECT_TRUE(on.pass) << on.to_text();
  for (const auto& f : on.safety) EXPECT_EQ(f.active_s, 0.0) << "vehicle " << f.id;
  skein::Scenario bare = sc;
  bare.safety.enabled = false;
  const monitor::Summary off = sim::run(bare, nullptr);
  EXPECT_TRUE(same_within(on.max_turn_formation_error_m, off.max_turn_formation_error_m, 1e-3));
  EXPECT_TRUE(same_within(on.steady_rms_formation_error_m, off.steady_rms_formation_error_m, 1e-3));
  skein::Scenario judged = sc;
  judged.safety.intent = false;
  const monitor::Summary without_plans = sim::run(judged, nullptr);
  EXPECT_FALSE(without_plans.pass) << "the plans are what make the difference";
  EXPECT_GT(without_plans.max_turn_formation_error_m, sc.criteria.max_turn_formation_error_m.value_or(0.1));
}

// Where no pair comes within twice the filter's radius and buffer, the filter costs the
// formation nothing: every shipped scenario's formation errors with the filter on are those
// of the flight without it, within 1 mm.
TEST(SafetyCost, EveryShippedScenarioWithRoomFliesAsWithoutTheFilter) {
  int compared = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(SKEIN_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    skein::Scenario sc = config::load_scenario(e.path().string());
    if (!sc.safety.enabled) continue;
    skein::Scenario bare = sc;
    bare.safety.enabled = false;
    const monitor::Summary off = sim::run(bare, nullptr);
    if (off.min_separation_m < 2.0 * (sc.safety.radius_m + sc.safety.buffer_m)) continue;
    const monitor::Summary on = sim::run(sc, nullptr);
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(same_within(on.max_turn_formation_error_m, off.max_turn_formation_error_m, 1e-3))
        << name << ": turns " << on.max_turn_formation_error_m << " against " << off.max_turn_formation_error_m;
    EXPECT_TRUE(same_within(on.steady_rms_formation_error_m, off.steady_rms_formation_error_m, 1e-3))
        << name << ": steady " << on.steady_rms_formation_error_m << " against " << off.steady_rms_formation_error_m;
    EXPECT_TRUE(same_within(on.max_formation_error_m, off.max_formation_error_m, 1e-3))
        << name << ": largest " << on.max_formation_error_m << " against " << off.max_formation_error_m;
    ++compared;
  }
  EXPECT_GE(compared, 20);
}
