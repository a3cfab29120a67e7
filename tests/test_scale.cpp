// Swarms beyond a few dozen vehicles (docs/scale.md): the grid against a scan of every
// point, the closest pair against every pair, the worker team against a plain loop, and
// whole flights: the same bytes at 1, 2 and 4 threads, and listening within the derived
// radius the same bytes as hearing every vehicle.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <random>
#include <sstream>
#include <stdexcept>

#include "skein/config/loader.hpp"
#include "skein/control/consensus.hpp"
#include "skein/control/leadership.hpp"
#include "skein/link/bus.hpp"
#include "skein/link/neighbours.hpp"
#include "skein/sim/sim.hpp"
#include "skein/sim/workers.hpp"

using namespace skein;

namespace {

std::vector<Eigen::Vector3d> random_points(int n, double span, std::uint32_t seed, bool lattice = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-span, span);
  std::uniform_int_distribution<int> cell(-5, 5);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i)
    p.push_back(lattice ? Eigen::Vector3d(3.0 * cell(rng), 3.0 * cell(rng), 10.0)  // many equal distances
                        : Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng)));
  return p;
}

/// A level flight of n vehicles on a 3 m grid (bench/make_swarm.py's), with extra keys.
std::string swarm_yaml(int n, double duration_s, const std::string& extra = "") {
  std::ostringstream y;
  const int cols = std::max(1, static_cast<int>(std::lround(std::sqrt(n - 1.0))));
  y << "name: scale" << n << "\nduration_s: " << duration_s << "\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n";
  for (int f = 1; f < n; ++f) y << "  - {id: " << f << ", role: follower}\n";
  y << "formation:\n  initial: grid\n  patterns:\n    grid:\n";
  for (int i = 0; i < n - 1; ++i)
    y << "      " << i + 1 << ": [" << -3.0 * (i / cols + 1) << ", " << 3.0 * (i % cols - (cols - 1) / 2.0) << ", 0]\n";
  y << "path: {waypoints_m: [[0, 0], [1000, 0]], cruise_speed_mps: 2.0, accel_mps2: 0.5, start_s: 0.5}\n"
       "altitude: {initial_m: 10}\n"
       "controller:\n  consensus: {gain: 0.3, graph: all, nearest: 4}\n"
    << extra << "criteria: {min_separation_m: 1.0}\n";
  return y.str();
}

std::string fly(const Scenario& sc, int threads) {
  std::ostringstream csv;
  sim::run(sc, &csv, {}, {}, threads);
  return csv.str();
}

}  // namespace

TEST(NeighbourGrid, FindsWhatAScanOfEveryPointFinds) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const auto p = random_points(400, 60.0, seed);
    NeighbourGrid grid(7.0);
    grid.build(p);
    for (const auto& q : random_points(50, 70.0, seed + 100))
      for (const double r : {0.0, 2.5, 7.0}) {
        std::vector<std::size_t> got, want;
        grid.within(q, r, [&](std::size_t i) { got.push_back(i); });
        for (std::size_t i = 0; i < p.size(); ++i)
          if ((p[i] - q).squaredNorm() <= r * r) want.push_back(i);
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want) << "seed " << seed << " r " << r;
      }
  }
}

TEST(NeighbourGrid, ClosestPairIsTheFirstOfEveryPairScanned) {
  for (std::uint32_t seed = 1; seed <= 6; ++seed)
    for (const bool lattice : {false, true})
      for (const double guess : {0.01, 1.0, 500.0}) {
        const auto p = random_points(300, 80.0, seed, lattice);
        ClosestPair want;
        for (std::size_t a = 0; a < p.size(); ++a)
          for (std::size_t b = a + 1; b < p.size(); ++b)
            if (const double d = (p[a] - p[b]).norm(); d < want.distance_m)
              want = ClosestPair{d, static_cast<int>(a), static_cast<int>(b)};
        const ClosestPair got = closest_pair(p, guess);
        EXPECT_EQ(got.distance_m, want.distance_m);
        EXPECT_EQ(got.a, want.a) << "seed " << seed << (lattice ? " lattice" : "") << " guess " << guess;
        EXPECT_EQ(got.b, want.b);
      }
  EXPECT_LT(closest_pair({Eigen::Vector3d::Zero()}, 1.0).a, 0) << "one point has no pair";
}

TEST(Workers, EveryItemOnceAndTheFirstErrorRethrown) {
  for (const int threads : {1, 2, 4}) {
    sim::Workers w(threads);
    for (const std::size_t n : {0u, 1u, 7u, 1000u}) {
      std::vector<std::atomic<int>> seen(n);
      w.run(n, [&](std::size_t i) { ++seen[i]; });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(seen[i].load(), 1) << threads << " threads, item " << i;
    }
    EXPECT_THROW(w.run(100, [](std::size_t i) { if (i == 42) throw std::runtime_error("x"); }), std::runtime_error);
    std::atomic<int> after{0};
    w.run(10, [&](std::size_t) { ++after; });
    EXPECT_EQ(after.load(), 10) << "usable after an error";
  }
  EXPECT_THROW(sim::Workers(0), std::invalid_argument);
}

TEST(Consensus, NearestTakesTheKClosestOfTheGraph) {
  std::vector<VehicleStateMsg> s(8);
  Inbox in;
  for (int i = 0; i < 8; ++i) {
    s[i].vehicle_id = i + 1;
    s[i].p_W = Eigen::Vector3d(1.0 + i, 0, 10);   // vehicle i + 1 at i + 1 m from the origin
    s[i].formation_error_m = Eigen::Vector3d(0.01 * (i + 1), 0, 0);
  }
  for (int i = 7; i >= 0; --i) in.states.push_back(&s[static_cast<size_t>(i)]);
  ConsensusParams p;
  p.gain = 1.0;
  p.nearest = 3;
  const Eigen::Vector2d c = consensus_correction(99, Eigen::Vector2d::Zero(), Eigen::Vector3d(0, 0, 10), in, p);
  EXPECT_NEAR(c.x(), 0.01 + 0.02 + 0.03, 1e-15) << "vehicles 1, 2, 3";
  p.nearest = 0;
  EXPECT_NEAR(consensus_correction(99, Eigen::Vector2d::Zero(), Eigen::Vector3d(0, 0, 10), in, p).x(), 0.36, 1e-12);
  p.radius_m = 2.5;
  EXPECT_NEAR(consensus_correction(99, Eigen::Vector2d::Zero(), Eigen::Vector3d(0, 0, 10), in, p).x(), 0.03, 1e-15)
      << "within 2.5 m: vehicles 1 and 2";
}

TEST(Election, OnlyWitnessesVoteAndTakeOver) {
  // Five witnesses (0..4) of a larger swarm; the leader 0 is gone. Vehicle 1 takes over
  // when three witnesses, itself included, are live and say so.
  auto lost = [](int id, std::int64_t step, bool votes) { return Heard{id, Role::Follower, 1, step, true, votes}; };
  const Leadership view{0, 1};
  const std::int64_t k = 100, live = 25;
  std::vector<Heard> heard = {lost(2, 99, true), lost(7, 99, false), lost(8, 99, false), lost(9, 99, false)};
  EXPECT_FALSE(elect(1, Role::Follower, view, heard, k, live, 5, true).took_over) << "2 of 5 witnesses";
  heard.push_back(lost(3, 99, true));
  EXPECT_TRUE(elect(1, Role::Follower, view, heard, k, live, 5, true).took_over) << "3 of 5 witnesses";
  EXPECT_FALSE(elect(6, Role::Follower, view, {lost(1, 99, true), lost(2, 99, true), lost(3, 99, true)}, k, live, 5, false)
                   .took_over)
      << "not a witness";
  // Every vehicle a witness: the rule of a small swarm.
  EXPECT_TRUE(elect(1, Role::Follower, view, {lost(2, 99, true), lost(3, 99, true)}, k, live, 4, true).took_over);
}

TEST(Bus, AnInterestGetsTheVehiclesWithinItsRadiusAndTheIdsItNames) {
  InMemoryBus bus(nullptr, 0, 5.0);
  for (int id = 0; id < 20; ++id) {
    VehicleStateMsg m;
    m.vehicle_id = id;
    m.p_W = Eigen::Vector3d(2.0 * id, 0, 10);
    bus.publish(m);
  }
  bus.commit();
  Interest interest;
  interest.p_W = Eigen::Vector3d(20, 0, 10);  // vehicle 10's place
  interest.radius_m = 4.5;
  interest.ids = {0, 19};
  Inbox in;
  bus.inbox_for(10, 0, &interest, &in);
  std::vector<int> ids;
  for (const VehicleStateMsg* s : in.states) ids.push_back(s->vehicle_id);
  EXPECT_EQ(ids, (std::vector<int>{0, 8, 9, 11, 12, 19})) << "by id, without itself";
  bus.inbox_for(10, 0, nullptr, &in);
  EXPECT_EQ(in.states.size(), 19u) << "no interest: every other vehicle";
}

TEST(ScaleFlight, TheSameBytesAtOneTwoAndFourThreads) {
  for (const std::string& extra : {std::string(), std::string("  reference_mode: trajectory\n")}) {
    const Scenario sc = config::parse_scenario(swarm_yaml(70, 3.0, extra), "scale");
    ASSERT_TRUE(std::isfinite(sc.listen_radius_m())) << "beyond 50 vehicles a vehicle listens within a radius";
    const std::string one = fly(sc, 1);
    EXPECT_EQ(fly(sc, 2), one);
    EXPECT_EQ(fly(sc, 4), one);
  }
  const Scenario ring = config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/ring12_circuit.yaml");
  EXPECT_EQ(fly(ring, 3), fly(ring, 1)) << "a shipped scenario";
}

TEST(ScaleFlight, ListeningWithinTheDerivedRadiusChangesNothing) {
  // Every vehicle of a 70-vehicle flight hears all (listen_radius_m: 0) or only those
  // within the derived radius, its leader and its witnesses: what lies beyond cannot
  // change a command, so the flights are the same bytes.
  const Scenario near = config::parse_scenario(swarm_yaml(70, 4.0), "near");
  const Scenario all = config::parse_scenario(swarm_yaml(70, 4.0, "  listen_radius_m: 0\n"), "all");
  ASSERT_TRUE(std::isfinite(near.listen_radius_m()));
  ASSERT_FALSE(std::isfinite(all.listen_radius_m()));
  EXPECT_EQ(fly(near, 2), fly(all, 2));
}

TEST(ScaleFlight, ARadiusTooSmallToHoldTheNeighboursIsRefused) {
  try {
    config::parse_scenario(swarm_yaml(70, 1.0, "  listen_radius_m: 3\n"), "small");
    FAIL() << "accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("controller.listen_radius_m"), std::string::npos) << e.what();
  }
}
