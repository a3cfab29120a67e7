// The judge: FlightRecorder's metrics and criteria on synthetic state streams whose answers
// are computed by hand from the scenario's definition (docs/metrics.md), not by the recorder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <sstream>

#include "skein/control/formation.hpp"
#include "skein/control/path.hpp"
#include "skein/config/loader.hpp"
#include "skein/link/mcap.hpp"
#include "skein/monitor/flight_mcap.hpp"
#include "skein/monitor/metrics.hpp"
#include "skein/monitor/timeseries.hpp"

using namespace skein;

namespace {

constexpr double kTol = 1e-12;

// Leader hovering at the origin for 20 s (steps 0..1000 at 50 Hz), one follower at
// (-3, 3, 0) in the leader's frame, whose heading is the path's initial +x. The reference
// never moves, so every row from k = settle_window_s / dt = 250 on is steady and level.
const char* kHover = R"(name: judge
duration_s: 20
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
formation:
  initial: one
  patterns:
    one: {1: [-3, 3, 0]}
path:
  waypoints_m: [[0, 0]]
altitude:
  initial_m: 10
criteria:
  steady_rms_formation_error_m: 0.03
  max_formation_error_m: 0.05
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.6
  max_altitude_error_m: 0.03
  max_settling_time_s: 12
)";

skein::VehicleStateMsg state(int id, std::int64_t k, const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
  skein::VehicleStateMsg m;
  m.vehicle_id = id;
  m.role = id == 0 ? skein::Role::Leader : skein::Role::Follower;
  m.step = k;
  m.t_s = static_cast<double>(k) * 0.02;
  m.p_W = m.truth_p_W = p;  // perfect sensing: the belief is the truth
  m.v_W = m.truth_v_W = v;
  return m;
}

/// Flies the hover scenario with the leader at p_L(k) and the follower at its slot plus
/// err(k) along +y (the leader's left); returns the summary.
monitor::Summary fly_hover(const skein::Scenario& sc, const std::function<Eigen::Vector3d(std::int64_t)>& p_L,
                           const std::function<double(std::int64_t)>& err, std::string* csv_out = nullptr,
                           std::int64_t stop_after = -1) {
  std::ostringstream csv;
  monitor::FlightRecorder rec(sc, &csv);
  const std::int64_t last = stop_after >= 0 ? stop_after : sc.steps();
  for (std::int64_t k = 0; k <= last; ++k) {
    const Eigen::Vector3d L = p_L(k);
    const Eigen::Vector3d slot = L + Eigen::Vector3d(-3, 3, 0);
    rec.add(k, {state(0, k, L, Eigen::Vector3d::Zero()),
                state(1, k, slot + Eigen::Vector3d(0, err(k), 0), Eigen::Vector3d::Zero())});
  }
  if (csv_out) *csv_out = csv.str();
  return rec.finish();
}

const monitor::CriterionResult& criterion(const monitor::Summary& s, const std::string& name) {
  for (const auto& c : s.criteria)
    if (c.name == name) return c;
  throw std::runtime_error("no criterion " + name);
}

Eigen::Vector3d origin(std::int64_t) { return Eigen::Vector3d(0, 0, 10); }

}  // namespace

TEST(Metrics, SteadyRmsOverTheSteadyRowsOnlyAndRmsMaxOverAll) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  ASSERT_EQ(sc.steps(), 1000);
  // 0.01 m before step 500, 0.04 m from it: rows 0..499 and 500..1000.
  const monitor::Summary s = fly_hover(sc, origin, [](std::int64_t k) { return k < 500 ? 0.01 : 0.04; });
  // Steady rows: 250..1000, i.e. 250 at 0.01 m and 501 at 0.04 m.
  const double steady = std::sqrt((250 * 1e-4 + 501 * 16e-4) / 751.0);
  const double all = std::sqrt((500 * 1e-4 + 501 * 16e-4) / 1001.0);
  ASSERT_EQ(s.followers.size(), 1u);
  EXPECT_NEAR(s.followers[0].steady_rms_m, steady, kTol);
  EXPECT_NEAR(s.followers[0].rms_m, all, kTol);
  EXPECT_NEAR(s.followers[0].max_m, 0.04, kTol);
  EXPECT_NEAR(s.steady_rms_formation_error_m, steady, kTol);
  EXPECT_EQ(s.steps, 1001);
  EXPECT_NEAR(s.duration_s, 20.0, kTol);
  EXPECT_TRUE(std::isnan(s.max_turn_formation_error_m)) << "no turn: no turn window";
  EXPECT_FALSE(criterion(s, "steady_rms_formation_error_m").pass) << steady << " > 0.03";
  EXPECT_TRUE(criterion(s, "max_formation_error_m").pass);
}

TEST(Metrics, TheCsvMarksExactlyTheSteadyRows) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  std::string csv;
  fly_hover(sc, origin, [](std::int64_t) { return 0.0; }, &csv);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line.substr(line.size() - 18), "steady,turn_window");
  int k = 0, wrong = 0;
  while (std::getline(in, line)) {
    const char steady = line[line.size() - 3];
    wrong += steady != (k >= 250 ? '1' : '0');
    ++k;
  }
  EXPECT_EQ(k, 1001);
  EXPECT_EQ(wrong, 0);
}

TEST(Metrics, SettlingIsTheStartOfTheFirstFullWindowBelowTheThreshold) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  // 0.5 m until step 500 (t = 10 s), then 0.05 m (<= settled_error_m 0.1) to the end.
  const monitor::Summary s = fly_hover(sc, origin, [](std::int64_t k) { return k < 500 ? 0.5 : 0.05; });
  ASSERT_EQ(s.settling.size(), 1u);
  EXPECT_NEAR(s.settling[0].second, 10.0, kTol);
  EXPECT_TRUE(criterion(s, "max_settling_time_s").pass);
  // One sample above the threshold inside the window restarts it after that sample.
  const monitor::Summary b = fly_hover(sc, origin, [](std::int64_t k) { return k < 500 || k == 600 ? 0.5 : 0.05; });
  EXPECT_NEAR(b.settling[0].second, 12.02, kTol);
  EXPECT_FALSE(criterion(b, "max_settling_time_s").pass) << "12.02 s > 12 s";
}

TEST(Metrics, ARunThatEndsBeforeAFullWindowHasNotSettled) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  // Below the threshold only for the last 3 s (the window is 5 s).
  const monitor::Summary s = fly_hover(sc, origin, [](std::int64_t k) { return k < 850 ? 0.5 : 0.05; });
  EXPECT_TRUE(std::isinf(s.settling[0].second)) << s.settling[0].second;
  EXPECT_FALSE(criterion(s, "max_settling_time_s").pass);
  // And a recording stopped early (the monitor interrupted) the same.
  const monitor::Summary e = fly_hover(sc, origin, [](std::int64_t) { return 0.0; }, nullptr, 200);
  EXPECT_TRUE(std::isinf(e.settling[0].second)) << "4 s recorded, 5 s window";
}

TEST(Metrics, SeparationWithItsPairAndTime) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  // At step 600 the follower is 0.8 m from the leader; otherwise at its slot (sqrt(18) m).
  monitor::FlightRecorder rec(sc, nullptr);
  for (std::int64_t k = 0; k <= sc.steps(); ++k) {
    const Eigen::Vector3d L(0, 0, 10);
    const Eigen::Vector3d F = k == 600 ? L + Eigen::Vector3d(0.48, 0.64, 0) : L + Eigen::Vector3d(-3, 3, 0);
    rec.add(k, {state(1, k, F, Eigen::Vector3d::Zero()), state(0, k, L, Eigen::Vector3d::Zero())});  // any order
  }
  const monitor::Summary s = rec.finish();
  EXPECT_NEAR(s.min_separation_m, 0.8, kTol);
  EXPECT_EQ(s.min_separation_pair[0], 0);
  EXPECT_EQ(s.min_separation_pair[1], 1);
  EXPECT_NEAR(s.min_separation_t_s, 12.0, kTol);
  EXPECT_FALSE(criterion(s, "min_separation_m").pass);
  EXPECT_NEAR(s.followers[0].max_m, std::hypot(3.48, 2.36), 1e-9) << "the slot error at that step";
}

TEST(Metrics, WaypointMissAndAltitudeError) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  // Leader held 0.5 m off the only waypoint (3-4-5) and 0.02 m above the altitude reference.
  const monitor::Summary s =
      fly_hover(sc, [](std::int64_t) { return Eigen::Vector3d(0.3, 0.4, 10.02); }, [](std::int64_t) { return 0.0; });
  EXPECT_NEAR(s.max_waypoint_miss_m, 0.5, kTol);
  EXPECT_TRUE(criterion(s, "max_waypoint_miss_m").pass);
  EXPECT_NEAR(s.max_altitude_error_m, 0.02, 1e-12);
  EXPECT_NEAR(s.max_level_altitude_error_m, 0.02, 1e-12);
  EXPECT_NEAR(s.followers[0].max_m, 0.0, kTol) << "the slot moves with the leader";
}

TEST(Metrics, AMissingVehicleLeavesItsColumnsEmptyAndIsNotJudged) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  std::ostringstream csv;
  monitor::FlightRecorder rec(sc, &csv);
  rec.add(0, {state(0, 0, Eigen::Vector3d(0, 0, 10), Eigen::Vector3d::Zero())});
  const monitor::Summary s = rec.finish();
  std::string header, row;
  std::istringstream in(csv.str());
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_NE(row.find(",,,,"), std::string::npos) << row;
  EXPECT_NEAR(s.followers[0].max_m, 0.0, kTol);
  EXPECT_TRUE(std::isinf(s.min_separation_m)) << "one vehicle: no pair";
  EXPECT_FALSE(criterion(s, "min_separation_m").pass) << "a separation never measured does not pass";
}

// A vehicle silent for the last second is lost. One the run killed on purpose (skein run
// --kill) is reported as such and not counted against max_vehicles_lost; any other is.
TEST(Metrics, AnIntendedLossIsReportedAndNotCounted) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  const auto fly = [&](std::vector<int> intended) {
    monitor::FlightRecorder rec(sc, nullptr, std::move(intended));
    for (std::int64_t k = 0; k <= sc.steps(); ++k) {
      std::vector<skein::VehicleStateMsg> row = {state(1, k, Eigen::Vector3d(-3, 3, 10), Eigen::Vector3d::Zero())};
      if (k < 500) row.push_back(state(0, k, Eigen::Vector3d(0, 0, 10), Eigen::Vector3d::Zero()));  // lost at 10 s
      rec.add(k, row);
    }
    return rec.finish();
  };
  const monitor::Summary unintended = fly({});
  ASSERT_EQ(unintended.vehicles_lost.size(), 1u);
  EXPECT_FALSE(unintended.vehicles_lost[0].intended);
  EXPECT_EQ(criterion(unintended, "max_vehicles_lost").value, 1.0);
  EXPECT_FALSE(criterion(unintended, "max_vehicles_lost").pass);
  const monitor::Summary intended = fly({0});
  ASSERT_EQ(intended.vehicles_lost.size(), 1u);
  EXPECT_TRUE(intended.vehicles_lost[0].intended);
  EXPECT_NEAR(intended.vehicles_lost[0].last_seen_t_s, 9.98, 1e-9);
  EXPECT_EQ(criterion(intended, "max_vehicles_lost").value, 0.0);
  EXPECT_TRUE(criterion(intended, "max_vehicles_lost").pass);
  EXPECT_NE(intended.to_text().find("vehicle 0 lost (last heard at t = 9.98 s, killed on purpose)"), std::string::npos);
  EXPECT_EQ(intended.to_json()["faults"][0]["intended"], true);
  const monitor::Summary other = fly({1});  // another vehicle was meant: this loss counts
  EXPECT_EQ(criterion(other, "max_vehicles_lost").value, 1.0);
}

// A corner: the turn window spans one horizon before the arc to settle_window_s after it.
TEST(Metrics, TurnMaximumOnlyInsideTheTurnWindow) {
  const std::string yaml = std::string(kHover)
                               .replace(std::string(kHover).find("waypoints_m: [[0, 0]]"), 21,
                                        "waypoints_m: [[0, 0], [50, 0], [50, 50]]\n  turn_radius_m: 8")
                               .replace(std::string(kHover).find("duration_s: 20"), 14, "duration_s: 60");
  const skein::Scenario sc = config::parse_scenario(yaml, "turn.yaml");
  const skein::PathReference path(sc.path);
  // By hand: cruise 2 m/s, accel 0.5 m/s^2 -> ramp Ta = pi V / (2 a) = 2 pi s covering
  // V Ta / 2 = 2 pi m; the arc (R 8, 90 deg) starts at 50 - 8 tan 45 = 42 m and is 4 pi m long.
  const double start = sc.path.start_s, Ta = 2 * M_PI;
  const double arc_begin = start + Ta + (42.0 - 2 * M_PI) / 2.0, arc_end = arc_begin + 4 * M_PI / 2.0;
  ASSERT_TRUE(path.at(arc_begin + 0.05).in_turn);
  ASSERT_FALSE(path.at(arc_begin - 0.05).in_turn);
  ASSERT_FALSE(path.at(arc_end + 0.05).in_turn);
  const double horizon = sc.controller.horizon_steps * sc.control_dt_s;
  ASSERT_LT(15.0 + 0.011, arc_begin - horizon) << "the burst at 15 s lies before the turn window";
  ASSERT_GT(arc_begin - 1.0, arc_begin - horizon) << "and the one at arc_begin - 1 s inside it";
  // 0.5 m one second before the arc (inside the window), 0.7 m at t = 15 s (outside).
  auto err = [&](double t) { return std::abs(t - (arc_begin - 1.0)) < 0.011 ? 0.5 : std::abs(t - 15.0) < 0.011 ? 0.7 : 0.0; };
  monitor::FlightRecorder rec(sc, nullptr);
  for (std::int64_t k = 0; k <= sc.steps(); ++k) {
    const double t = static_cast<double>(k) * sc.control_dt_s;
    const skein::PathSample p = path.at(t);
    const Eigen::Vector3d L(p.p_W.x(), p.p_W.y(), 10), vL(p.v_W.x(), p.v_W.y(), 0);
    const Eigen::Vector2d heading = p.tangent_W;  // the judge's heading: the reference path's
    const Eigen::Vector3d slot = skein::formation_point(L, heading, Eigen::Vector3d(-3, 3, 0));
    const Eigen::Vector3d left(-heading.y(), heading.x(), 0);
    rec.add(k, {state(0, k, L, vL), state(1, k, slot + err(t) * left, vL)});
  }
  const monitor::Summary s = rec.finish();
  EXPECT_NEAR(s.max_turn_formation_error_m, 0.5, 1e-9);
  EXPECT_NEAR(s.max_formation_error_m, 0.7, 1e-9);
}

// timeseries.csv's columns come from one declaration: the header holds every declared
// column once per vehicle and follower, readers find the ids through it, and a column the
// declaration lacks cannot be asked for.
TEST(Timeseries, TheHeaderIsTheDeclarationAndReadersAreHeldToIt) {
  std::ostringstream os;
  skein::monitor::TimeseriesWriter w(&os, {0, 3, 12}, {3, 12});
  const std::string header = os.str().substr(0, os.str().find('\n'));
  const size_t cells = static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  EXPECT_EQ(cells, 2 + 3 * skein::monitor::kVehicleColumns.size() + 2 * skein::monitor::kFollowerColumns.size() +
                       skein::monitor::kSwarmColumns.size());
  EXPECT_EQ(skein::monitor::vehicle_ids(header), (std::vector<int>{0, 3, 12}));
  EXPECT_EQ(skein::monitor::follower_ids(header), (std::vector<int>{3, 12}));
  EXPECT_NE(header.find("," + skein::monitor::vehicle_column(12, "safety_stalest_s") + ","), std::string::npos);
  EXPECT_THROW(skein::monitor::vehicle_column(0, "no_such_column"), std::logic_error);
  EXPECT_THROW(skein::monitor::follower_column(3, "x_m"), std::logic_error);
  // A row with one vehicle absent and no follower judged: as many cells as the header.
  skein::VehicleStateMsg m;
  m.vehicle_id = 3;
  w.row(0.02, 1, {{3, &m}}, {}, skein::monitor::SwarmCells{});
  const std::string row = os.str().substr(header.size() + 1);
  EXPECT_EQ(static_cast<size_t>(std::count(row.begin(), row.end(), ',')) + 1, cells);
}

// The scene of a row, read back as JSON: an entity per vehicle with its body where the
// state puts it (to the millimetre), its safe-radius sphere, its slot where the recorder
// judged it; on trail steps each trail; and the pairs. The file written around it closes
// whole, with a channel per vehicle and topic.
TEST(FlightMcap, TheSceneIsJsonWithEveryVehicleWhereItsStatePutsIt) {
  const skein::Scenario sc = config::parse_scenario(kHover, "judge.yaml");
  const std::string path = testing::TempDir() + "/scene.mcap";
  mcap::Writer w(path, "skein");
  monitor::FlightMcap flight(&w, sc, "module skein { };");
  monitor::FlightRecorder rec(sc, nullptr);
  std::vector<skein::VehicleStateMsg> row = {state(0, 0, Eigen::Vector3d(0.12345, -1, 10), Eigen::Vector3d::Zero()),
                                             state(1, 0, Eigen::Vector3d(-3, 3.0004, 10), Eigen::Vector3d::Zero())};
  row[1].avoiding_id = 0;
  const monitor::RowSummary rs = rec.add(0, row);
  const nlohmann::json scene = nlohmann::json::parse(flight.scene(0, row, rs, rec.judged()));
  std::map<std::string, nlohmann::json> by_id;
  for (const auto& e : scene["entities"]) by_id[e["id"]] = e;
  ASSERT_EQ(by_id.size(), 5u);  // two vehicles, their trails, the pairs
  const auto& body = by_id["vehicle_0"]["spheres"][0]["pose"]["position"];
  EXPECT_DOUBLE_EQ(body["x"].get<double>(), 0.123);
  EXPECT_DOUBLE_EQ(body["z"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(by_id["vehicle_1"]["spheres"][0]["pose"]["position"]["y"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(by_id["vehicle_0"]["spheres"][1]["size"]["x"].get<double>(), 2 * sc.avoidance.safe_radius_m);
  EXPECT_EQ(by_id["vehicle_0"]["cubes"].size(), 0u);  // the leader has no slot
  const auto& slot = by_id["vehicle_1"]["cubes"][0]["pose"]["position"];
  EXPECT_NEAR(slot["x"].get<double>(), rec.judged().at(1).desired_W_m.x(), 5e-4);
  EXPECT_EQ(by_id["pairs"]["lines"].size(), 2u);  // the avoiding pair and the closest pair
  EXPECT_EQ(by_id["trail_1"]["lines"][0]["points"].size(), 1u);
  const std::string cdr("\x00\x01\x00\x00", 4);  // an encapsulation header alone
  flight.state(0, 0, monitor::FlightMcap::kNoPublishTime, cdr);
  flight.state(1, 0, 42, cdr);
  flight.row(0, row, rs, rec.judged());
  flight.finish("name: judge\n", nlohmann::json{{"pass", true}});
  w.close();
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes.substr(bytes.size() - 8), std::string("\x89MCAP0\r\n", 8));
  for (const char* topic : {"/skein/vehicle_0/state", "/skein/vehicle_1/state", "/skein/scene"})
    EXPECT_NE(bytes.find(topic), std::string::npos) << topic;
}

TEST(FlightMcap, ASwarmBeyondAHundredRecordsItsSceneAndReferencesLessOften) {
  const monitor::RecordingOptions small = monitor::RecordingOptions::for_swarm(monitor::RecordingOptions::kLargeSwarm);
  const monitor::RecordingOptions large = monitor::RecordingOptions::for_swarm(monitor::RecordingOptions::kLargeSwarm + 1);
  const monitor::RecordingOptions defaults;
  EXPECT_EQ(small.scene_hz, defaults.scene_hz);
  EXPECT_EQ(small.trail_s, defaults.trail_s);
  EXPECT_EQ(small.reference_hz, defaults.reference_hz);
  EXPECT_LT(large.scene_hz, defaults.scene_hz);
  EXPECT_EQ(large.trail_s, 0.0);
  EXPECT_LT(large.reference_hz, defaults.reference_hz);
}

// What the vehicles sent: two processes of vehicle 1 (a restart) and one of vehicle 2,
// summed by hand.
TEST(Traffic, SumsTheProcessesPerVehicleAndPerKindOverTheirSeconds) {
  const auto file = [](int id, double seconds, std::int64_t state_bytes, std::int64_t ref_bytes) {
    nlohmann::json topics = {{"states", {{"samples", 10}, {"datagrams", 30}, {"bytes", state_bytes}}}};
    if (ref_bytes > 0) topics["references"] = {{"samples", 5}, {"datagrams", 10}, {"bytes", ref_bytes}};
    return nlohmann::json{{"vehicle", id},
                          {"delivery", "unicast"},
                          {"mission_epoch_ns", 1'000'000'000},
                          {"written_ns", 1'000'000'000 + static_cast<std::int64_t>(seconds * 1e9)},
                          {"topics", topics}};
  };
  nlohmann::json never = file(3, 4.0, 999, 0);
  never["mission_epoch_ns"] = 0;  // no mission came: it flew nothing
  const nlohmann::json t = skein::monitor::traffic_json({file(1, 4.0, 4000, 8000), file(1, 6.0, 2000, 0),
                                                         file(2, 10.0, 5000, 0), never});
  ASSERT_FALSE(t.is_null());
  EXPECT_EQ(t["delivery"], "unicast");
  EXPECT_DOUBLE_EQ(t["seconds"].get<double>(), 10.0);  // the longest process: the flight
  EXPECT_DOUBLE_EQ(t["bytes_per_s"].get<double>(), (4000 + 8000 + 2000 + 5000) / 10.0);
  EXPECT_DOUBLE_EQ(t["bytes_per_vehicle_second"].get<double>(), 19000.0 / 20.0);  // 10 s of each vehicle
  EXPECT_EQ(t["topics"]["states"]["samples"], 30);
  EXPECT_EQ(t["topics"]["states"]["datagrams"], 90);
  EXPECT_DOUBLE_EQ(t["topics"]["references"]["bytes_per_s"].get<double>(), 800.0);
  ASSERT_EQ(t["vehicles"].size(), 2u);
  EXPECT_EQ(t["vehicles"][0]["id"], 1);
  EXPECT_DOUBLE_EQ(t["vehicles"][0]["bytes_per_s"].get<double>(), 14000.0 / 10.0);
  EXPECT_DOUBLE_EQ(t["vehicles"][1]["datagrams_per_s"].get<double>(), 3.0);
  const std::string line = skein::monitor::traffic_text(t);
  EXPECT_NE(line.find("0.95 kB per vehicle-second"), std::string::npos) << line;
  EXPECT_TRUE(skein::monitor::traffic_json({never}).is_null());
  EXPECT_EQ(skein::monitor::traffic_text(nullptr), "");
}
