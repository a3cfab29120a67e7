// Faults: the optimal assignment against brute force, the election rule over a table of
// term and liveness cases, and flights that lose their leader (in a straight leg, in a
// turn) or have it cut off by a partition, in skein sim.
#include <algorithm>
#include <numeric>

#include <gtest/gtest.h>

#include "skein/control/assignment.hpp"
#include "skein/control/leadership.hpp"
#include "skein/config/loader.hpp"
#include "skein/plant/random.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;
using skein::Heard;
using skein::Leadership;
using skein::Role;

TEST(Assignment, EqualsBruteForceOnSmallSets) {
  plant::Rng rng(5);
  for (int trial = 0; trial < 300; ++trial) {
    const int cols = 1 + static_cast<int>(rng.uniform() * 6), rows = 1 + static_cast<int>(rng.uniform() * cols);
    Eigen::MatrixXd c(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) c(i, j) = trial % 3 == 0 ? std::floor(rng.uniform() * 4) : 10 * rng.uniform();
    const std::vector<int> a = skein::min_cost_assignment(c);
    ASSERT_EQ(static_cast<int>(a.size()), rows);
    std::vector<int> sorted = a;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "distinct columns";
    double got = 0;
    for (int i = 0; i < rows; ++i) got += c(i, a[static_cast<size_t>(i)]);
    // Brute force: every injection of rows into columns.
    std::vector<int> perm(static_cast<size_t>(cols));
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < rows; ++i) s += c(i, perm[static_cast<size_t>(i)]);
      best = std::min(best, s);
    } while (std::next_permutation(perm.begin(), perm.end()));
    ASSERT_NEAR(got, best, 1e-9) << "trial " << trial << "\n" << c;
  }
  EXPECT_THROW(skein::min_cost_assignment(Eigen::MatrixXd::Zero(3, 2)), std::invalid_argument);
}

TEST(Election, FollowsTheRuleOverATableOfCases) {
  // Vehicles 0 (leader, term 1), 1, 2, 3; now k = 100, live within 25 steps.
  const std::int64_t k = 100, live = 25;
  // A follower in a case says it has lost the leader (its pre-vote) when its step is 99;
  // `lost` cases say otherwise.
  auto h = [](int id, Role r, std::uint32_t term, std::int64_t step) { return Heard{id, r, term, step, false}; };
  auto lost = [](int id, std::uint32_t term, std::int64_t step) { return Heard{id, Role::Follower, term, step, true}; };
  struct Case {
    const char* what;
    int self;
    Role role;
    Leadership view;
    std::vector<Heard> heard;
    Role role_after;
    Leadership view_after;
  };
  const Role F = Role::Follower, L = Role::Leader;
  const std::vector<Case> cases{
      {"leader live: nothing changes", 2, F, {0, 1}, {h(0, L, 1, 99), h(1, F, 1, 99), h(3, F, 1, 99)}, F, {0, 1}},
      {"leader silent: the lowest live follower takes over", 1, F, {0, 1}, {h(0, L, 1, 50), lost(2, 1, 99), lost(3, 1, 99)}, L, {1, 2}},
      {"leader silent, a majority lost it: one other and itself of four are not more than half", 1, F, {0, 1},
       {h(0, L, 1, 50), lost(2, 1, 99), h(3, F, 1, 99)}, F, {0, 1}},
      {"leader silent to it alone (the others hear it): no term is started", 1, F, {0, 1},
       {h(0, L, 1, 50), h(2, F, 1, 99), h(3, F, 1, 99)}, F, {0, 1}},
      {"a pre-vote of another term does not count", 1, F, {0, 1}, {h(0, L, 1, 50), lost(2, 1, 99), lost(3, 0, 99)}, F, {0, 1}},
      {"a silent follower's pre-vote does not count", 1, F, {0, 1}, {h(0, L, 1, 50), lost(2, 1, 99), lost(3, 1, 40)}, F, {0, 1}},
      {"leader silent: a higher id waits", 2, F, {0, 1}, {h(0, L, 1, 50), lost(1, 1, 99), lost(3, 1, 99)}, F, {0, 1}},
      {"leader and 1 silent: 2 and 3 are no majority of 4", 2, F, {0, 1}, {h(0, L, 1, 50), h(1, F, 1, 60), h(3, F, 1, 99)}, F, {0, 1}},
      {"a higher term is adopted", 3, F, {0, 1}, {h(0, L, 1, 99), h(1, L, 2, 99), h(2, F, 2, 99)}, F, {1, 2}},
      {"a stale leader steps down", 0, L, {0, 1}, {h(1, L, 2, 99), h(2, F, 2, 99)}, F, {1, 2}},
      {"a tie of terms: the lower id leads", 2, L, {2, 3}, {h(1, L, 3, 99)}, F, {1, 3}},
      {"a tie of terms: the lower id stays", 1, L, {1, 3}, {h(2, L, 3, 99)}, L, {1, 3}},
      {"a silent higher-term leader is not adopted", 3, F, {0, 1}, {h(0, L, 1, 99), h(1, L, 2, 10)}, F, {0, 1}},
      {"never heard counts as silent", 1, F, {0, 1}, {h(0, L, 1, -1), lost(2, 1, 99), lost(3, 1, 99)}, L, {1, 2}},
      {"no quorum: a follower cut off alone holds", 3, F, {0, 1}, {h(0, L, 1, 50), h(1, F, 1, 50), h(2, F, 1, 50)}, F, {0, 1}},
      {"no quorum: two of four are not a majority", 2, F, {0, 1}, {h(0, L, 1, 50), h(1, F, 1, 50), h(3, F, 1, 99)}, F, {0, 1}},
  };
  for (const Case& c : cases) {
    const skein::ElectionResult r = skein::elect(c.self, c.role, c.view, c.heard, k, live, 4);
    EXPECT_EQ(r.role, c.role_after) << c.what;
    EXPECT_EQ(r.view.leader, c.view_after.leader) << c.what;
    EXPECT_EQ(r.view.term, c.view_after.term) << c.what;
    EXPECT_EQ(r.took_over, c.role == F && c.role_after == L) << c.what;
    EXPECT_EQ(r.stepped_down, c.role == L && c.role_after == F) << c.what;
    // The pre-vote it publishes: a follower of a leader it does not hear.
    const bool leader_heard = std::any_of(c.heard.begin(), c.heard.end(), [&](const Heard& x) {
      return x.id == r.view.leader && x.step >= 0 && k - x.step <= live;
    });
    EXPECT_EQ(r.leader_lost, r.role == F && r.view.leader != c.self && !leader_heard) << c.what;
  }
}

namespace {

monitor::Summary fly(const std::string& extra, std::string* csv = nullptr) {
  std::string yaml = R"(name: lost
duration_s: 110
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
formation:
  initial: square
  patterns:
    square: {1: [-3, 3, 0], 2: [-3, -3, 0], 3: [-6, 0, 0]}
path:
  waypoints_m: [[0, 0], [50, 0], [50, 50], [100, 50], [100, 0]]
  start_s: 2
criteria:
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
  max_settling_time_s: 15
)";
  yaml += extra;
  const skein::Scenario sc = config::parse_scenario(yaml, "lost.yaml");
  std::ostringstream out;
  const monitor::Summary s = sim::run(sc, csv ? &out : nullptr);
  if (csv) *csv = out.str();
  return s;
}

}  // namespace

TEST(LostLeader, ANewLeaderTakesOverAndCompletesTheMission) {
  for (double t : {16.0, 28.0}) {  // the first straight leg; inside the first turn (its arc spans 23-32 s)
    const monitor::Summary s = fly("  max_vehicles_lost: 1\n  max_leader_handover_s: 2\nfaults:\n  - {t_s: " +
                                   std::to_string(t) + ", lose: 0}\n");
    EXPECT_TRUE(s.pass) << t << "\n" << s.to_text();
    ASSERT_EQ(s.leader_changes.size(), 1u) << t;
    EXPECT_EQ(s.leader_changes[0].to, 1);
    EXPECT_EQ(s.leader_changes[0].term, 2u);
    EXPECT_LE(s.leader_changes[0].handover_s, 1.0) << "followers wait leader_timeout_s (0.5 s) and a step";
    ASSERT_EQ(s.vehicles_lost.size(), 1u);
    EXPECT_TRUE(s.leaders_at_once.empty()) << "the dead leader's last sample is no second leader";
    EXPECT_GE(s.min_separation_m, 1.0);
    EXPECT_LE(s.settling.back().second, 15.0) << "formation back within its settle threshold";
  }
}

TEST(LostLeader, ALostVehicleFailsAScenarioThatDoesNotExpectIt) {
  const monitor::Summary s = fly("faults:\n  - {t_s: 30, lose: 3}\n");
  EXPECT_FALSE(s.pass);
  EXPECT_EQ(s.vehicles_lost.size(), 1u);
  EXPECT_TRUE(s.leader_changes.empty()) << "a follower's loss changes no leader";
}

TEST(LostLeader, APartitionThatIsolatesTheLeaderLeavesOneLeaderAfterItHeals) {
  // The leader cut off from the followers for 3 s: follower 1 takes over (term 2); when the
  // partition heals, the old leader hears the stronger term and steps down.
  std::string csv;
  const monitor::Summary s = fly("network:\n  partitions:\n    - {start_s: 30, end_s: 33, a: [0], b: [1, 2, 3]}\n", &csv);
  ASSERT_GE(s.leader_changes.size(), 1u);
  EXPECT_EQ(s.leader_changes[0].to, 1);
  EXPECT_TRUE(s.vehicles_lost.empty());
  EXPECT_GE(s.min_separation_m, 1.0);
  // The last row: exactly one vehicle leads, vehicle 1 in term 2.
  std::istringstream in(csv);
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line)) last = line;
  std::vector<std::string> h, v;
  for (std::istringstream a(header); std::getline(a, line, ',');) h.push_back(line);
  for (std::istringstream b(last); std::getline(b, line, ',');) v.push_back(line);
  ASSERT_EQ(h.size(), v.size());
  int leaders = 0;
  for (size_t i = 0; i < h.size(); ++i)
    if (h[i].size() > 5 && h[i].substr(h[i].size() - 5) == "_role" && v[i] == "leader") {
      ++leaders;
      EXPECT_EQ(h[i], "v1_role");
      EXPECT_EQ(v[i + 1], "2") << "term";
    }
  EXPECT_EQ(leaders, 1);
  EXPECT_EQ(s.leader_changes.back().to, 1) << "vehicle 1 leads at the end";
  // While it lasted, both led: the split is reported, as long as the rows in which two
  // vehicles have the role leader (counted here from the CSV), from the takeover to the
  // step-down after the heal.
  int split_rows = 0;
  std::istringstream rows(csv);
  std::getline(rows, line);
  while (std::getline(rows, line)) {
    int n = 0;
    for (size_t at = 0; (at = line.find(",leader,", at)) != std::string::npos; ++at) ++n;
    split_rows += n > 1 ? 1 : 0;
  }
  ASSERT_EQ(s.leaders_at_once.size(), 1u);
  const monitor::LeadersAtOnce& split = s.leaders_at_once[0];
  EXPECT_EQ(split.leaders, (std::vector<int>{0, 1}));
  EXPECT_NEAR(split.t_s, s.leader_changes[0].t_s, 1e-9) << "from the takeover";
  EXPECT_GE(split.until_t_s, 33.0 - 1e-9) << "until the old leader hears the stronger term, once it heals";
  EXPECT_NEAR(split.duration_s(s.control_dt_s), split_rows * s.control_dt_s, 1e-9);
  EXPECT_NE(s.to_text().find("leaders 0 and 1 led at once"), std::string::npos) << s.to_text();
}
