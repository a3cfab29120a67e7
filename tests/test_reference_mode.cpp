// The O(1) reference mode (controller.reference_mode: trajectory): a follower's reference made
// from the leader's trajectory (reference_from) equals, in every field and bit, the one the
// leader sends in the study's per-follower mode, at every step of whole flights, through a
// pattern change, a takeover with re-assigned slots, wind and sensor noise; and a flight in
// either mode writes the same CSV, byte for byte.
#include <gtest/gtest.h>

#include <sstream>

#include "skein/link/bus.hpp"
#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"
#include "skein/sim/sim.hpp"

namespace sa = skein;

namespace {

const std::string kDir = std::string(SKEIN_SOURCE_DIR) + "/scenarios/";

void expect_same(const sa::FormationRefMsg& a, const sa::FormationRefMsg& b, std::int64_t k) {
  ASSERT_EQ(a.follower_id, b.follower_id) << "step " << k;
  EXPECT_EQ(a.leader_id, b.leader_id) << "step " << k;
  EXPECT_EQ(a.issue_step, b.issue_step) << "step " << k;
  EXPECT_EQ(a.issue_t_s, b.issue_t_s) << "step " << k;
  EXPECT_EQ(a.dt_s, b.dt_s) << "step " << k;
  EXPECT_EQ(a.sequence, b.sequence) << "step " << k;
  EXPECT_EQ(a.term, b.term) << "step " << k;
  EXPECT_EQ(a.slot_id, b.slot_id) << "step " << k;
  ASSERT_EQ(a.p_W.size(), b.p_W.size());
  for (size_t j = 0; j < a.p_W.size(); ++j) {
    // Exact: the same arithmetic on the same inputs, not merely close.
    ASSERT_EQ(a.p_W[j], b.p_W[j]) << "step " << k << " follower " << a.follower_id << " sample " << j;
    ASSERT_EQ(a.v_W[j], b.v_W[j]) << "step " << k << " follower " << a.follower_id << " sample " << j;
  }
}

/// Flies sc like skein sim (faults included) and checks every reference every step.
/// Returns the number of references compared.
std::int64_t compare_every_reference(const sa::Scenario& sc) {
  auto cache = std::make_shared<const sa::FormationController>(sc);
  std::vector<sa::Vehicle> vehicles;
  vehicles.reserve(sc.vehicles.size());
  const auto field = sa::turbulence_field(sc);
  for (const auto& spec : sc.vehicles) vehicles.emplace_back(sc, spec.id, cache, field);
  sa::Network network(sc.network, sc.control_dt_s);
  sa::InMemoryBus bus(&network, sc.network_retention_steps());
  sa::ReferenceMaker maker(sc.schedule());
  sa::FormationRefMsg made;
  std::vector<bool> lost(vehicles.size(), false);
  std::int64_t compared = 0;
  for (std::int64_t k = 0; k <= sc.steps(); ++k) {
    const double t = static_cast<double>(k) * sc.control_dt_s;
    for (size_t i = 0; i < vehicles.size(); ++i)
      for (const sa::FaultEvent& f : sc.faults)
        if (!lost[i] && f.vehicle == vehicles[i].id() && t >= f.t_s - 1e-9) {
          lost[i] = true;
          bus.remove(f.vehicle);
        }
    for (size_t i = 0; i < vehicles.size(); ++i) {
      if (lost[i]) continue;
      sa::Vehicle& v = vehicles[i];
      bus.publish(v.control(k, bus.inbox_for(v.id())));
      const sa::LeaderTrajectoryMsg* traj = v.trajectory();
      EXPECT_EQ(traj == nullptr, v.references().empty()) << "step " << k;
      for (const auto& r : v.references()) {
        EXPECT_TRUE(maker.make(*traj, r.follower_id, &made)) << "step " << k << " follower " << r.follower_id;
        expect_same(r, made, k);
        ++compared;
        bus.publish(r);
      }
      if (traj) {  // no reference for a vehicle the leader sends none to (itself)
        EXPECT_FALSE(maker.make(*traj, v.id(), &made)) << "step " << k;
      }
      if (::testing::Test::HasFatalFailure()) return compared;
    }
    bus.commit();
    if (k < sc.steps())
      for (size_t i = 0; i < vehicles.size(); ++i)
        if (!lost[i]) vehicles[i].advance();
  }
  return compared;
}

std::string csv_of(sa::Scenario sc, bool trajectory) {
  sc.controller.trajectory_references = trajectory;
  std::ostringstream csv;
  skein::sim::run(sc, &csv);
  return csv.str();
}

}  // namespace

class EveryReference : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryReference, MadeFromTheTrajectoryEqualsTheLeaders) {
  const sa::Scenario sc = skein::config::load_scenario(kDir + GetParam() + ".yaml");
  const std::int64_t n = compare_every_reference(sc);
  EXPECT_GT(n, sc.steps()) << "too few references compared";
}

// The square in turns; the 12-vehicle two-ring circuit; the comprehensive manoeuvre
// (altitude changes, pattern change); a takeover in a turn (slots re-assigned, re-based
// on the heir); wind, turbulence and GNSS noise; a network model with loss.
INSTANTIATE_TEST_SUITE_P(Flights, EveryReference,
                         ::testing::Values("square_turns", "ring12_circuit", "comprehensive", "faults/leader_lost_in_turn",
                                           "weather/wind_045_moderate", "network/square_turns_bursty30"));

TEST(ReferenceMode, BothModesWriteTheSameCsv) {
  for (const char* f : {"square_turns", "faults/leader_lost_in_turn", "network/square_turns_delay200"}) {
    const sa::Scenario sc = skein::config::load_scenario(kDir + f + ".yaml");
    const std::string per_follower = csv_of(sc, false), trajectory = csv_of(sc, true);
    EXPECT_GT(per_follower.size(), 100000u) << f;
    EXPECT_TRUE(per_follower == trajectory) << f << ": the CSVs differ";
  }
}

TEST(ReferenceMode, TheScenarioKeyIsChecked) {
  const sa::Scenario sc = skein::config::parse_scenario(
      "name: t\nduration_s: 1\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n"
      "path:\n  waypoints_m: [[0, 0], [10, 0]]\n  cruise_speed_mps: 1.0\naltitude:\n  initial_m: 10\n"
      "controller:\n  reference_mode: trajectory\n",
      "t.yaml");
  EXPECT_TRUE(sc.controller.trajectory_references);
  try {
    skein::config::parse_scenario(
        "name: t\nduration_s: 1\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n"
        "path:\n  waypoints_m: [[0, 0], [10, 0]]\n  cruise_speed_mps: 1.0\naltitude:\n  initial_m: 10\n"
        "controller:\n  reference_mode: broadcast\n",
        "t.yaml");
    FAIL() << "an unknown reference_mode was accepted";
  } catch (const skein::config::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("expected per_follower or trajectory, got 'broadcast'"), std::string::npos) << e.what();
  }
}
