// End to end in one process: every shipped scenario meets its own pass criteria and the
// level-flight ceilings; runs are byte-reproducible; consensus keeps the shape under a gust.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <sstream>

#include "skein/config/loader.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {

std::string scenario_path(const std::string& name) {
  return std::string(SKEIN_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

// Ceilings every level-flight scenario must meet (docs/metrics.md).
constexpr double kSteadyRmsCeiling_m = 0.05;
constexpr double kTurnMaxCeiling_m = 0.5;
constexpr double kLevelAltitudeCeiling_m = 0.05;
constexpr double kMinSeparation_m = 1.0;

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Csv parse_csv(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (first) c.header = cells; else c.rows.push_back(cells);
    first = false;
  }
  return c;
}

class ShippedScenario : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(ShippedScenario, MeetsItsPassCriteria) {
  const skein::Scenario sc = config::load_scenario(scenario_path(GetParam()));
  const monitor::Summary s = sim::run(sc, nullptr);
  EXPECT_TRUE(s.pass) << s.to_text();
  EXPECT_FALSE(s.criteria.empty());
  EXPECT_GE(s.min_separation_m, kMinSeparation_m);
  const bool level_flight = sc.altitude.segments.empty();
  if (level_flight) {
    EXPECT_LE(s.steady_rms_formation_error_m, kSteadyRmsCeiling_m) << s.to_text();
    if (std::isfinite(s.max_turn_formation_error_m)) {
      EXPECT_LE(s.max_turn_formation_error_m, kTurnMaxCeiling_m);
    }
    EXPECT_LE(s.max_level_altitude_error_m, kLevelAltitudeCeiling_m);
  }
}

INSTANTIATE_TEST_SUITE_P(All, ShippedScenario,
                         ::testing::Values("square_straight", "square_turns", "square_circuit",
                                           "triangle_straight", "triangle_turns", "triangle_circuit",
                                           "altitude_tracking", "comprehensive", "ring12_circuit"));

// The shipped flights in non-ideal conditions, each against its own criteria (looser than
// the calm-air ceilings above): wind, turbulence and sensor noise (scenarios/weather); the
// network model, 200 ms delay with 20 ms jitter or 30 % bursty loss, criteria at twice the
// calm ceilings (scenarios/network); a lost leader whose heir completes the mission
// (scenarios/faults).
class ConditionScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(ConditionScenario, MeetsItsPassCriteria) {
  const skein::Scenario sc = config::load_scenario(scenario_path(GetParam()));
  const monitor::Summary s = sim::run(sc, nullptr);
  EXPECT_TRUE(s.pass) << s.to_text();
  EXPECT_GT(s.criteria.size(), 1u);
  EXPECT_GE(s.min_separation_m, kMinSeparation_m);
  EXPECT_EQ(s.leader_changes.size(), sc.faults.size()) << "each lost leader handed over once";
}

INSTANTIATE_TEST_SUITE_P(
    All, ConditionScenario,
    ::testing::Values("weather/updraft", "weather/wind_000_light", "weather/wind_045_light", "weather/wind_090_light",
                      "weather/wind_135_light", "weather/wind_000_moderate", "weather/wind_045_moderate",
                      "weather/wind_090_moderate", "weather/wind_135_moderate", "network/square_turns_delay200",
                      "network/square_turns_bursty30", "network/triangle_turns_delay200", "network/triangle_turns_bursty30",
                      "network/headon_delay200", "network/headon_bursty30", "network/crossing_delay200",
                      "network/crossing_bursty30", "network/four_swap_delay200", "network/four_swap_bursty30",
                      "faults/leader_lost", "faults/leader_lost_in_turn"),
    [](const ::testing::TestParamInfo<const char*>& i) {
      std::string n = i.param;
      std::replace(n.begin(), n.end(), '/', '_');
      return n;
    });

TEST(Sim, SameScenarioTwiceGivesByteIdenticalCsv) {
  skein::Scenario sc = config::load_scenario(scenario_path("square_turns"));
  sc.duration_s = 40;
  sc.atmosphere.gusts.sigma_mps = 0.5;  // exercise the seeded streams too
  sc.atmosphere.turbulence.enabled = true;
  sc.atmosphere.turbulence.w20_mps = 5.0;
  sc.sensors.enabled = true;
  std::ostringstream a, b;
  sim::run(sc, &a);
  sim::run(sc, &b);
  EXPECT_GT(a.str().size(), 100000u);
  EXPECT_TRUE(a.str() == b.str());
  sc.atmosphere.seed = 2;
  std::ostringstream c;
  sim::run(sc, &c);
  EXPECT_FALSE(a.str() == c.str()) << "the seed must matter";
}

TEST(Sim, ACriterionThatFailsMakesTheRunFail) {
  skein::Scenario sc = config::load_scenario(scenario_path("triangle_straight"));
  sc.duration_s = 20;
  sc.criteria = {};
  sc.criteria.min_separation_m = 100.0;  // impossible
  const monitor::Summary s = sim::run(sc, nullptr);
  EXPECT_FALSE(s.pass);
  ASSERT_EQ(s.criteria.size(), 2u);  // and max_vehicles_lost, always checked
  EXPECT_EQ(s.criteria[0].name, "min_separation_m");
  EXPECT_FALSE(s.criteria[0].pass);
  EXPECT_TRUE(s.criteria[1].pass);
}

// Consensus: a gust pushes follower 2 sideways; with consensus on, the followers' errors
// relative to each other (the shape) stay measurably smaller than with it off. The measure
// is the RMS over the gust and recovery of max_ij |e_i - e_j| (the first tenths of a second,
// before the neighbours have heard of the gust, are the same either way).
TEST(Sim, ConsensusKeepsTheShapeUnderAGustOnOneFollower) {
  auto shape_error = [](double gain) {
    skein::Scenario sc = config::load_scenario(scenario_path("square_straight"));
    sc.duration_s = 45;
    sc.force_events.push_back({25.0, 8.0, 2, Eigen::Vector3d(0.0, 1.0, 0.0)});
    sc.controller.consensus.gain = gain;
    std::ostringstream out;
    sim::run(sc, &out);
    const Csv c = parse_csv(out.str());
    double sum2 = 0;
    int n = 0;
    for (const auto& r : c.rows) {
      const double t = std::stod(r[0]);
      if (t < 25.0 || t > 40.0) continue;
      std::map<int, Eigen::Vector2d> e;
      for (int id : {1, 2, 3})
        e[id] = Eigen::Vector2d(std::stod(r[c.col("f" + std::to_string(id) + "_err_x_m")]),
                                std::stod(r[c.col("f" + std::to_string(id) + "_err_y_m")]));
      double worst = 0;
      for (int i : {1, 2, 3})
        for (int j : {1, 2, 3}) worst = std::max(worst, (e[i] - e[j]).norm());
      sum2 += worst * worst;
      ++n;
    }
    return std::sqrt(sum2 / n);
  };
  // Measured: off 0.0132 m, default gain 0.3: 0.0101 m, gain 1.0: 0.0079 m.
  const double off = shape_error(0.0), on = shape_error(0.3), strong = shape_error(1.0);
  RecordProperty("shape_error_off_m", std::to_string(off));
  RecordProperty("shape_error_on_m", std::to_string(on));
  EXPECT_GT(off, 0.005) << "the gust must disturb the shape";
  EXPECT_LT(on, 0.85 * off) << "on " << on << " off " << off;
  EXPECT_LT(strong, on) << "more consensus gain keeps the shape better";
}
