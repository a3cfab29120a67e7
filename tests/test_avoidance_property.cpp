// Property: separation holds wherever the safety filter's stated conditions hold
// (docs/avoidance.md, "The guarantee"). Over seeded random scenarios of five families,
//   legacy    3 to 5 vehicles, spacings 1.1 to 4 m, slot swaps, crossings through other
//             vehicles and through the leader's position, straight paths and 90-degree turns,
//             wind up to 5 m/s with or without light turbulence (tilt limit 40 degrees);
//   crossing  2 to 12 followers on a grid (spacing 1.6 to 4 m) flying to a random
//             permutation of the slots at once, up to the envelope's fastest transition;
//   circle    4, 6 or 8 followers on a circle of radius 4 m, each to its antipodal point
//             through the centre, from the envelope's fastest transition to twice as slow;
//   squeeze   the legacy family with the leader's path through the middle of every swap
//             replaced by a swap through the leader itself (a square around it);
//   tight     3 to 8 followers holding a grid at 1.3 to 2 m on a square circuit, in steady
//             wind (numbered from 10000, a quarter as many as the others);
// each flown in `skein sim` with the line-of-sight avoidance and the safety filter on (the
// defaults) and with both off:
//   inside the conditions (a start with every pair at rest beyond the filter's radius, and
//   until the first step at which any vehicle found its barriers infeasible or judged a
//   neighbour by a bound older than it holds: its reach beyond safety.max_age_s, a promise
//   beyond safety.intent_max_age_s): the closest approach >= R_safe;
//   always:   min_sep(on) >= min(min_sep(off), R_safe) - tol  (never worse), tol = 2 cm;
//   always:   no command changed with fresh links while every pair is beyond twice its
//             stopping distance;
//   tight, on links up to 1 s: never outside the conditions, and the largest formation
//             error within 1 mm of the unprotected flight's (the filter costs nothing);
//   ideal network, over a shard: at least 97 % of the flights whose unprotected twin ends
//             within 5 cm of its slots end there protected too (liveness).
// Cases outside the conditions are counted, never dropped: each case prints one line
// "separation-case: ..." that scripts/separation_property.sh gathers into the table of
// docs/avoidance.md. SKEIN_PROPERTY_NETWORK flies every case under one network model
// (delay200, delay500, delay1000, bursty30, bursty60) and SKEIN_PROPERTY_SAFETY tunes its
// filter (a flow map of safety: keys). Sharded by ctest
// (GTEST_TOTAL_SHARDS / GTEST_SHARD_INDEX); SKEIN_PROPERTY_CASES sets the count (default
// 520). SKEIN_PROPERTY_DUMP=DIR also writes each case as DIR/<case>_on.yaml and _off.yaml
// (the real-time integration test flies a few of them distributed).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "skein/mission/feasibility.hpp"
#include "skein/config/loader.hpp"
#include "skein/plant/random.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {

constexpr double kTol = 0.02;

int case_count() {
  const char* e = std::getenv("SKEIN_PROPERTY_CASES");
  return e ? std::max(1, std::atoi(e)) : 520;
}

std::string network_block() {
  const char* e = std::getenv("SKEIN_PROPERTY_NETWORK");
  const std::string n = e ? e : "";
  if (n.empty()) return "";
  if (n.rfind("delay", 0) == 0) return "network: {delay_ms: " + n.substr(5) + ", jitter_ms: 20}\n";
  if (n.rfind("bursty", 0) == 0) return "network: {bursty: {loss: 0." + n.substr(6) + ", mean_burst: 5}}\n";
  ADD_FAILURE() << "SKEIN_PROPERTY_NETWORK: unknown model " << n;
  return "";
}

/// SKEIN_PROPERTY_SAFETY (a flow map, "{max_age_s: 1.1}") tunes the protected flights' filter.
/// Protected, the comfort layer flies too unless `comfort` is false (the filter alone).
std::string protection(bool on, bool comfort = true) {
  const char* tune = std::getenv("SKEIN_PROPERTY_SAFETY");
  if (!on) return "avoidance: {enabled: false}\nsafety: {enabled: false}\n";
  return std::string("avoidance: {enabled: ") + (comfort ? "true" : "false") + "}\n" +
         (tune ? std::string("safety: ") + tune + "\n" : "");
}

std::string pattern_text(const std::vector<std::array<double, 2>>& p) {
  std::ostringstream o;
  o << "{";
  for (size_t i = 0; i < p.size(); ++i) o << (i ? ", " : "") << i + 1 << ": [" << p[i][0] << ", " << p[i][1] << ", 0]";
  o << "}";
  return o.str();
}

std::string legacy_scenario(std::uint64_t seed, bool avoidance, bool through_leader) {
  plant::Rng r(seed);
  const int followers = 2 + static_cast<int>(r.uniform() * 3);  // 2..4
  const double s = 1.1 + 2.9 * r.uniform();                     // spacing, m
  std::vector<std::array<double, 2>> slots;
  const std::array<std::array<int, 2>, 6> grid{{{-1, 1}, {-1, -1}, {-2, 0}, {0, 1}, {0, -1}, {-2, 1}}};
  for (int i = 0; i < followers; ++i) slots.push_back({s * grid[static_cast<size_t>(i)][0], s * grid[static_cast<size_t>(i)][1]});
  std::vector<std::array<double, 2>> after = slots;
  int kind = static_cast<int>(r.uniform() * 3);
  if (through_leader) {
    // A square around the leader, each follower to the opposite corner through it.
    slots.clear();
    const std::array<std::array<double, 2>, 4> sq{{{1, 1}, {1, -1}, {-1, -1}, {-1, 1}}};
    for (int i = 0; i < followers; ++i) slots.push_back({s * sq[static_cast<size_t>(i)][0], s * sq[static_cast<size_t>(i)][1]});
    after = slots;
    for (auto& a : after) a = {-a[0], -a[1]};
    kind = 3;
  }
  if (kind == 0) {
    std::swap(after[0], after[1]);  // a swap across the track
  } else if (kind == 1) {
    after[0] = {s, -slots[0][1]};  // through the leader's position to the front
  } else if (kind == 2) {
    for (auto& a : after) a[1] = -a[1];  // mirror: everyone crosses the track
    if (followers > 2) std::swap(after[0], after[2]);
  }
  const bool turn = r.uniform() < 0.5;
  const double wind = 5.0 * r.uniform(), heading = 2 * M_PI * r.uniform();
  const bool turbulent = r.uniform() < 0.5;
  const double t_change = 8.0 + 4.0 * r.uniform(), transition = 4.0 + 6.0 * r.uniform();
  std::ostringstream y;
  y << "name: property_" << seed << "\nduration_s: 30\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n";
  for (int i = 0; i < followers; ++i) y << "  - {id: " << i + 1 << ", role: follower}\n";
  y << "formation:\n  initial: a\n  patterns:\n    a: " << pattern_text(slots) << "\n    b: " << pattern_text(after)
    << "\n  changes:\n    - {t_s: " << t_change << ", pattern: b, transition_s: " << transition << "}\n";
  y << "path:\n  waypoints_m: " << (turn ? "[[0, 0], [25, 0], [25, 40]]" : "[[0, 0], [80, 0]]")
    << "\n  cruise_speed_mps: 1.5\n  start_s: 1\n";
  y << "controller: {tilt_limit_deg: 40}\n";
  y << "atmosphere:\n  wind_mps: [" << wind * std::cos(heading) << ", " << wind * std::sin(heading) << ", 0]\n"
    << (turbulent ? "  turbulence: light\n" : "") << "  seed: " << (seed % 1000) + 1 << "\n";
  y << protection(avoidance) << network_block();
  return y.str();
}

/// The fastest transition of a move of length L the envelope allows: the smoothstep's peak
/// acceleration 6 L / T^2 plus the drag at its peak speed 1.5 L / T within what the tilt
/// leaves (feasibility.hpp).
double fastest_transition_s(double L, double accel_mps2, double drag_per_s) {
  double T = 0.5;
  while (6 * L / (T * T) + drag_per_s * 1.5 * L / T > accel_mps2) T += 0.1;
  return T;
}

/// Followers from slots `a` to slots `b` in one transition, in level flight.
std::string swap_scenario(const std::string& name, const std::vector<std::array<double, 2>>& a,
                          const std::vector<std::array<double, 2>>& b, double transition_s, bool on) {
  std::ostringstream y;
  y << "name: " << name << "\nduration_s: " << 16 + transition_s + 12 << "\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n";
  for (size_t i = 0; i < a.size(); ++i) y << "  - {id: " << i + 1 << ", role: follower}\n";
  y << "formation:\n  initial: a\n  patterns:\n    a: " << pattern_text(a) << "\n    b: " << pattern_text(b)
    << "\n  changes:\n    - {t_s: 12, pattern: b, transition_s: " << transition_s << "}\n";
  y << "path:\n  waypoints_m: [[0, 0], [200, 0]]\n  cruise_speed_mps: 1.5\n  start_s: 1\n";
  y << protection(on) << network_block();
  return y.str();
}

// The envelope of the default airframe at the default tilt limit (feasibility.hpp).
const plant::QuadrotorParams kAirframe;
const double kEnvelopeAccel = skein::kTiltReserve * kAirframe.gravity_mps2 * std::tan(skein::AttitudeParams{}.tilt_limit_rad);
const double kDragPerS = kAirframe.linear_drag_kgps.x() / kAirframe.mass_kg;

std::string crossing_scenario(std::uint64_t seed, bool on) {
  plant::Rng r(seed);
  const int n = 2 + static_cast<int>(r.uniform() * 11);  // 2..12 followers
  const double s = 1.6 + 2.4 * r.uniform();
  std::vector<std::array<double, 2>> a;
  const int cols = 4;
  for (int i = 0; i < n; ++i) a.push_back({-s * (1 + i / cols), s * (i % cols - 1.5)});
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(perm[static_cast<size_t>(i)], perm[static_cast<size_t>(r.uniform() * (i + 1))]);
  std::vector<std::array<double, 2>> b(static_cast<size_t>(n));
  double longest = 0.1;
  for (int i = 0; i < n; ++i) {
    b[static_cast<size_t>(i)] = a[static_cast<size_t>(perm[static_cast<size_t>(i)])];
    longest = std::max(longest, std::hypot(b[static_cast<size_t>(i)][0] - a[static_cast<size_t>(i)][0], b[static_cast<size_t>(i)][1] - a[static_cast<size_t>(i)][1]));
  }
  const double T = fastest_transition_s(longest, kEnvelopeAccel, kDragPerS) * (1.0 + r.uniform());
  return swap_scenario("crossing_" + std::to_string(seed), a, b, T, on);
}

std::string circle_scenario(std::uint64_t seed, int index, bool on) {
  plant::Rng r(seed);
  const int n = 4 + 2 * (index % 3);  // 4, 6, 8 followers
  const double R = 4.0, cx = -8.0, phase = r.uniform() * M_PI;
  std::vector<std::array<double, 2>> a, b;
  for (int i = 0; i < n; ++i) {
    const double th = phase + 2 * M_PI * i / n;
    a.push_back({cx + R * std::cos(th), R * std::sin(th)});
    b.push_back({cx - R * std::cos(th), -R * std::sin(th)});
  }
  const double T = fastest_transition_s(2 * R, kEnvelopeAccel, kDragPerS) * (1.0 + r.uniform());
  return swap_scenario("circle_" + std::to_string(seed), a, b, T, on);
}

/// A formation holding a tight shape on turns (no slot crosses another): 3 to 8 followers
/// on a grid three wide at 1.3 to 2 m, around the leader, a square circuit at 1.2 to 1.6 m/s
/// in up to 2 m/s of steady wind. The pairs the guarantee speaks for on slow links (plans).
std::string tight_scenario(std::uint64_t seed, bool on) {
  plant::Rng r(seed);
  const int n = 3 + static_cast<int>(r.uniform() * 6);  // 3..8 followers
  const double s = 1.3 + 0.7 * r.uniform();
  std::vector<std::array<double, 2>> a;
  for (int i = 0; a.size() < static_cast<size_t>(n); ++i) {
    const int row = i / 3, col = i % 3 - 1;
    if (row == 0 && col == 0) continue;  // the leader's place
    a.push_back({-s * row, s * col});
  }
  const double speed = 1.2 + 0.4 * r.uniform(), wind = 2.0 * r.uniform(), heading = 2 * M_PI * r.uniform();
  std::ostringstream y;
  y << "name: tight_" << seed << "\nduration_s: 70\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n";
  for (int i = 0; i < n; ++i) y << "  - {id: " << i + 1 << ", role: follower}\n";
  y << "formation:\n  initial: a\n  patterns:\n    a: " << pattern_text(a) << "\n";
  y << "path:\n  waypoints_m: [[0, 0], [30, 0], [30, 30], [0, 30], [0, 5]]\n  cruise_speed_mps: " << speed
    << "\n  accel_mps2: 0.5\n  start_s: 2\n";
  y << "atmosphere:\n  wind_mps: [" << wind * std::cos(heading) << ", " << wind * std::sin(heading) << ", 0]\n";
  // The filter alone: the comfort layer is off by default, and a shape held needs no dodge.
  y << protection(on, false) << network_block();
  return y.str();
}

/// The tight family's cases are numbered from here, beside the four families of c % 4.
constexpr int kTightBase = 10000;
int tight_count() { return std::max(1, case_count() / 4); }

const char* family(int c) {
  static const char* const names[4] = {"legacy", "crossing", "circle", "squeeze"};
  return c >= kTightBase ? "tight" : names[c % 4];
}

std::string case_scenario(int c, bool on) {
  const std::uint64_t seed = 9000 + static_cast<std::uint64_t>(c);
  if (c >= kTightBase) return tight_scenario(seed, on);
  switch (c % 4) {
    case 1: return crossing_scenario(seed, on);
    case 2: return circle_scenario(seed, c / 4, on);
    case 3: return legacy_scenario(seed, on, true);
    default: return legacy_scenario(seed, on, false);
  }
}

/// The first step at which any vehicle left the filter's conditions (a fallback, or a
/// neighbour judged beyond its bound's age; infinite: never) and the closest approach before it,
/// read from the flight's timeseries.csv.
struct Excursion {
  double t_s = std::numeric_limits<double>::infinity();
  double closest_before_m = std::numeric_limits<double>::infinity();
  // The first step at which a filter changed a command needlessly: its links fresh, and
  // every pair it is in beyond twice its stopping distance: 2 (D + v^2 / 2 alpha_b), v the
  // closing speed once both have accelerated toward each other at alpha over the attitude
  // loop's lag T, braking alone (one that holds its plan leaves the braking to the other:
  // safety.hpp), from the distance left after the lag (infinite: never).
  double needless_t_s = std::numeric_limits<double>::infinity();
};
/// What the needless check needs of the filter.
struct FilterFacts {
  double fresh_s, D, accel_mps2, brake_mps2, lag_s;
};
Excursion first_excursion(std::istream& csv, const FilterFacts& ff) {
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
    return out;
  };
  std::string line;
  std::getline(csv, line);
  const std::vector<std::string> head = split(line);
  struct Cols {
    int x, y, z, vx, vy, vz, safety, stalest, beyond;
  };
  std::vector<Cols> v;
  for (size_t i = 0; i < head.size(); ++i)
    if (head[i].size() > 4 && head[i][0] == 'v' && head[i].substr(head[i].find('_')) == "_x_m") {
      const std::string p = head[i].substr(0, head[i].find('_') + 1);
      auto at = [&](const std::string& name) {
        return static_cast<int>(std::find(head.begin(), head.end(), p + name) - head.begin());
      };
      v.push_back(Cols{at("x_m"), at("y_m"), at("z_m"), at("vx_mps"), at("vy_mps"), at("vz_mps"), at("safety"),
                       at("safety_stalest_s"), at("safety_beyond")});
    }
  Excursion e;
  while (std::getline(csv, line)) {
    const std::vector<std::string> r = split(line);
    auto num = [&](int col) { return std::stod(r[static_cast<size_t>(col)]); };
    std::vector<Eigen::Vector3d> p, vel;
    std::vector<bool> needless_candidate;
    bool out = false;
    for (const Cols& c : v) {
      if (static_cast<size_t>(c.stalest) >= r.size() || r[static_cast<size_t>(c.x)].empty()) continue;  // not heard this row
      p.emplace_back(num(c.x), num(c.y), num(c.z));
      vel.emplace_back(num(c.vx), num(c.vy), num(c.vz));
      const std::string& s = r[static_cast<size_t>(c.safety)];
      needless_candidate.push_back(s == "active" && num(c.stalest) <= ff.fresh_s);
      out = out || s == "fallback" || r[static_cast<size_t>(c.beyond)] == "1";
    }
    for (size_t i = 0; i < p.size() && !std::isfinite(e.needless_t_s); ++i) {
      if (!needless_candidate[i]) continue;
      bool roomy = true;
      for (size_t j = 0; j < p.size() && roomy; ++j) {
        if (j == i) continue;
        const Eigen::Vector3d dp = p[i] - p[j];
        const double d = dp.norm(), closing = std::max(0.0, -dp.dot(vel[i] - vel[j]) / std::max(d, 1e-9));
        const double T = ff.lag_s, v_lag = closing + 2.0 * ff.accel_mps2 * T, left = d - closing * T - ff.accel_mps2 * T * T;
        roomy = left > 2.0 * (ff.D + v_lag * v_lag / (2.0 * ff.brake_mps2));
      }
      if (roomy) e.needless_t_s = std::stod(r[0]);
    }
    if (out) {
      e.t_s = std::stod(r[0]);
      break;
    }
    for (size_t i = 0; i < p.size(); ++i)
      for (size_t j = i + 1; j < p.size(); ++j) e.closest_before_m = std::min(e.closest_before_m, (p[i] - p[j]).norm());
  }
  return e;
}

class SeparationProperty : public ::testing::TestWithParam<int> {};

// Liveness: of the flights whose unprotected twin ends within 5 cm of its slots, how many
// end there protected too. On the ideal network the shard's share must stay at least
// kLiveShare (the whole grid's target is 98 %: docs/avoidance.md, "Liveness"; a shard of
// about 160 such flights is allowed a little less). Slow links are measured, not held to
// it here (their targets are missed).
constexpr double kAtSlot_m = 0.05, kLiveShare = 0.97;
struct Liveness {
  int able = 0, made = 0;
};
Liveness& liveness() {
  static Liveness l;
  return l;
}
class LivenessCheck : public ::testing::Environment {
 public:
  void TearDown() override {
    const Liveness& l = liveness();
    if (std::getenv("SKEIN_PROPERTY_NETWORK") || l.able < 100) return;
    std::printf("liveness: %d of %d flights end at their slots (%.1f %%)\n", l.made, l.able, 100.0 * l.made / l.able);
    EXPECT_GE(l.made, kLiveShare * l.able) << l.made << " of " << l.able
                                           << " flights end at their slots on the ideal network, below "
                                           << 100 * kLiveShare << " %";
  }
};
const ::testing::Environment* const kLiveness = ::testing::AddGlobalTestEnvironment(new LivenessCheck);

}  // namespace

TEST_P(SeparationProperty, HoldsInsideTheStatedConditionsAndIsNeverWorse) {
  const int c = GetParam();
  if (const char* dir = std::getenv("SKEIN_PROPERTY_DUMP")) {
    for (bool on : {true, false}) {
      std::ofstream f(std::string(dir) + "/" + std::to_string(c) + (on ? "_on.yaml" : "_off.yaml"));
      f << case_scenario(c, on);
      ASSERT_TRUE(f.good()) << "cannot write to " << dir;
    }
  }
  skein::Scenario on, off;
  try {
    on = config::parse_scenario(case_scenario(c, true), "on.yaml");
    off = config::parse_scenario(case_scenario(c, false), "off.yaml");
  } catch (const config::ScenarioError& e) {
    std::printf("separation-case: case=%d family=%s refused=1\n", c, family(c));
    GTEST_SKIP() << "refused as unflyable: " << e.what();  // counted by the script, not judged
  }
  const double R = on.avoidance.safe_radius_m;
  const double D = on.safety.radius_m + on.safety.buffer_m;
  // A feasible start: every pair, at rest in its first slot, beyond the filter's radius.
  double closest_start = 1e9;
  const skein::FormationSchedule sched = on.schedule();
  std::vector<Eigen::Vector3d> start;
  for (const skein::VehicleSpec& v : on.vehicles) start.push_back(v.role == skein::Role::Leader ? Eigen::Vector3d::Zero() : sched.offset(v.id, 0.0));
  for (size_t i = 0; i < start.size(); ++i)
    for (size_t j = i + 1; j < start.size(); ++j) closest_start = std::min(closest_start, (start[i] - start[j]).norm());
  std::stringstream csv;
  const monitor::Summary a = sim::run(on, &csv), b = sim::run(off, nullptr);
  double fallback_s = 0, beyond_s = 0, active_s = 0;
  for (const auto& f : a.safety) {
    fallback_s += f.fallback_s;
    beyond_s += f.beyond_age_s;
    active_s += f.active_s;
  }
  // The flight is inside the conditions until its first excursion; the closest approach
  // before it is what the guarantee speaks for.
  const skein::SafetyBounds bounds = on.safety_bounds();
  const Excursion x = first_excursion(csv, FilterFacts{bounds.period_s + 1e-9, D, bounds.accel_mps2,
                                                      bounds.brake_mps2(on.safety), bounds.lag_s});
  const bool inside = closest_start > D && !std::isfinite(x.t_s);
  std::printf("separation-case: case=%d family=%s vehicles=%zu inside=%d inside_until_s=%.2f closest_inside=%.4f on=%.4f "
              "off=%.4f fallback_s=%.2f beyond_age_s=%.2f active_s=%.2f steady=%.4f end=%.4f end_off=%.4f\n",
              c, family(c), on.vehicles.size(), inside ? 1 : 0, std::min(x.t_s, on.duration_s), x.closest_before_m,
              a.min_separation_m, b.min_separation_m, fallback_s, beyond_s, active_s, a.steady_rms_formation_error_m,
              a.end_formation_error_m, b.end_formation_error_m);
  if (b.end_formation_error_m <= kAtSlot_m) {
    ++liveness().able;
    liveness().made += a.end_formation_error_m <= kAtSlot_m ? 1 : 0;
  }
  RecordProperty("min_sep_on", std::to_string(a.min_separation_m));
  RecordProperty("min_sep_off", std::to_string(b.min_separation_m));
  RecordProperty("inside", inside ? 1 : 0);
  if (closest_start > D) {
    EXPECT_GE(x.closest_before_m, R) << "case " << c << " (" << family(c) << "): closer than the safe radius before its first "
                                     << "excursion at t = " << x.t_s << " s\n" << case_scenario(c, true);
  }
  if (c >= kTightBase && on.network.max_delay_s() <= 1.0 + 0.02 + 1e-9) {
    // A shape held on links up to 1 s: its pairs are exempt by their plans, so the flight
    // never leaves the filter's conditions and the filter costs the formation nothing.
    EXPECT_FALSE(std::isfinite(x.t_s)) << "case " << c << " (tight): left the conditions at t = " << x.t_s << " s\n"
                                       << case_scenario(c, true);
    EXPECT_NEAR(a.max_formation_error_m, b.max_formation_error_m, 1e-3) << "case " << c << " (tight)\n" << case_scenario(c, true);
  }
  EXPECT_FALSE(std::isfinite(x.needless_t_s))
      << "case " << c << " (" << family(c) << "): the filter changed a command at t = " << x.needless_t_s
      << " s with fresh links and every pair beyond twice its stopping distance\n" << case_scenario(c, true);
  EXPECT_GE(a.min_separation_m, std::min(b.min_separation_m, R) - kTol)
      << "case " << c << ": on " << a.min_separation_m << " off " << b.min_separation_m << "\n" << case_scenario(c, true);
}

INSTANTIATE_TEST_SUITE_P(Seeded, SeparationProperty, ::testing::Range(0, case_count()));
INSTANTIATE_TEST_SUITE_P(Tight, SeparationProperty, ::testing::Range(kTightBase, kTightBase + tight_count()));
