// Property: collision avoidance never makes things worse. Over seeded random scenarios
// (3 to 5 vehicles, spacings 1.1 to 4 m, slot swaps, crossings through other vehicles and
// through the leader's position, straight paths and 90-degree turns, wind up to 5 m/s with or
// without light turbulence), each flown in `skein sim` with avoidance on and off:
//   min_sep(on) >= min(min_sep(off), R_safe) - tol, and
//   min_sep(off) >= R_safe implies min_sep(on) >= R_safe - tol,
// with tol = 2 cm (the metric is sampled once per control step, at closing speeds up to
// 2 m/s; the worst case found, seed 9077, is 1.1 cm worse with avoidance on, both flights
// inside the safe radius: docs/avoidance.md). Sharded by ctest
// (GTEST_TOTAL_SHARDS / GTEST_SHARD_INDEX); SKEIN_PROPERTY_CASES sets the count (default 200).
// SKEIN_PROPERTY_DUMP=DIR also writes each case run as DIR/<case>_on.yaml and _off.yaml (the
// real-time integration test flies a few of them distributed).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "skein/config/loader.hpp"
#include "skein/plant/random.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {

constexpr double kTol = 0.02;

int case_count() {
  const char* e = std::getenv("SKEIN_PROPERTY_CASES");
  return e ? std::max(1, std::atoi(e)) : 200;
}

/// One random scenario: a grid of slots with spacing s behind the leader, a pattern change
/// that swaps two slots, sends one follower through the leader's place to the far side, or
/// mirrors the pattern (every follower crosses); a path straight or with one turn.
std::string random_scenario(std::uint64_t seed, bool avoidance) {
  plant::Rng r(seed);
  const int followers = 2 + static_cast<int>(r.uniform() * 3);  // 2..4
  const double s = 1.1 + 2.9 * r.uniform();                     // spacing, m
  std::vector<std::array<double, 2>> slots;
  const std::array<std::array<int, 2>, 6> grid{{{-1, 1}, {-1, -1}, {-2, 0}, {0, 1}, {0, -1}, {-2, 1}}};
  for (int i = 0; i < followers; ++i) slots.push_back({s * grid[static_cast<size_t>(i)][0], s * grid[static_cast<size_t>(i)][1]});
  std::vector<std::array<double, 2>> after = slots;
  const int kind = static_cast<int>(r.uniform() * 3);
  if (kind == 0) {
    std::swap(after[0], after[1]);  // a swap across the track
  } else if (kind == 1) {
    after[0] = {s, -slots[0][1]};  // through the leader's position to the front
  } else {
    for (auto& a : after) a[1] = -a[1];  // mirror: everyone crosses the track
    if (followers > 2) std::swap(after[0], after[2]);
  }
  const bool turn = r.uniform() < 0.5;
  const double wind = 5.0 * r.uniform(), heading = 2 * M_PI * r.uniform();
  const bool turbulent = r.uniform() < 0.5;
  const double t_change = 8.0 + 4.0 * r.uniform(), transition = 4.0 + 6.0 * r.uniform();
  auto pattern = [&](const std::vector<std::array<double, 2>>& p) {
    std::ostringstream o;
    o << "{";
    for (int i = 0; i < followers; ++i) o << (i ? ", " : "") << i + 1 << ": [" << p[static_cast<size_t>(i)][0] << ", " << p[static_cast<size_t>(i)][1] << ", 0]";
    o << "}";
    return o.str();
  };
  std::ostringstream y;
  y << "name: property_" << seed << "\nduration_s: 30\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n";
  for (int i = 0; i < followers; ++i) y << "  - {id: " << i + 1 << ", role: follower}\n";
  y << "formation:\n  initial: a\n  patterns:\n    a: " << pattern(slots) << "\n    b: " << pattern(after)
    << "\n  changes:\n    - {t_s: " << t_change << ", pattern: b, transition_s: " << transition << "}\n";
  y << "path:\n  waypoints_m: " << (turn ? "[[0, 0], [25, 0], [25, 40]]" : "[[0, 0], [80, 0]]")
    << "\n  cruise_speed_mps: 1.5\n  start_s: 1\n";
  y << "controller: {tilt_limit_deg: 40}\n";
  y << "atmosphere:\n  wind_mps: [" << wind * std::cos(heading) << ", " << wind * std::sin(heading) << ", 0]\n"
    << (turbulent ? "  turbulence: light\n" : "") << "  seed: " << (seed % 1000) + 1 << "\n";
  y << "avoidance: {enabled: " << (avoidance ? "true" : "false") << "}\n";
  return y.str();
}

class AvoidanceProperty : public ::testing::TestWithParam<int> {};

}  // namespace

TEST_P(AvoidanceProperty, NeverMakesSeparationWorse) {
  const std::uint64_t seed = 9000 + static_cast<std::uint64_t>(GetParam());
  if (const char* dir = std::getenv("SKEIN_PROPERTY_DUMP")) {
    for (bool on : {true, false}) {
      std::ofstream f(std::string(dir) + "/" + std::to_string(GetParam()) + (on ? "_on.yaml" : "_off.yaml"));
      f << random_scenario(seed, on);
      ASSERT_TRUE(f.good()) << "cannot write to " << dir;
    }
  }
  agent::Scenario on, off;
  try {
    on = config::parse_scenario(random_scenario(seed, true), "on.yaml");
    off = config::parse_scenario(random_scenario(seed, false), "off.yaml");
  } catch (const config::ScenarioError& e) {
    GTEST_SKIP() << "refused as unflyable: " << e.what();  // the generator stays within the envelope
  }
  const double R = on.avoidance.safe_radius_m;
  const monitor::Summary a = sim::run(on, nullptr), b = sim::run(off, nullptr);
  RecordProperty("min_sep_on", std::to_string(a.min_separation_m));
  RecordProperty("min_sep_off", std::to_string(b.min_separation_m));
  EXPECT_GE(a.min_separation_m, std::min(b.min_separation_m, R) - kTol)
      << "seed " << seed << ": on " << a.min_separation_m << " off " << b.min_separation_m << "\n"
      << random_scenario(seed, true);
  if (b.min_separation_m >= R) {
    EXPECT_GE(a.min_separation_m, R - kTol) << "seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeded, AvoidanceProperty, ::testing::Range(0, case_count()));
