// The avoidance scenarios (scenarios/avoidance/), each flown in `skein sim` three ways:
// with neither the line-of-sight strategy nor the safety filter the crossing followers
// come closer than the safe radius (the case is a real threat); with the filter alone,
// and with both, the minimum separation stays at or above the safe radius; with both,
// every mover reaches its new slot, the formation error is back at its level-flight
// ceiling (steady-state criterion, 5 s after the swap) and the summary counts the
// activations.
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
