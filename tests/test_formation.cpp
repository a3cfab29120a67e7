// Formation geometry, reference generators and consensus.
#include <gtest/gtest.h>

#include "skein/control/consensus.hpp"
#include "skein/control/formation.hpp"
#include "skein/control/formation_reference.hpp"
#include "skein/control/path.hpp"

using namespace skein;

namespace {
Eigen::Vector2d rot(const Eigen::Vector2d& v, double a) {
  return Eigen::Vector2d(std::cos(a) * v.x() - std::sin(a) * v.y(), std::sin(a) * v.x() + std::cos(a) * v.y());
}
FormationSchedule two_patterns() {
  Pattern a{"a", {{1, Eigen::Vector3d(-3, 3, 0)}, {2, Eigen::Vector3d(-3, -3, 1)}}};
  Pattern b{"b", {{1, Eigen::Vector3d(-3, -3, 0)}, {2, Eigen::Vector3d(-6, 0, 0)}}};
  return FormationSchedule({a, b}, "a", {PatternChange{10.0, "b", 4.0}});
}
LeaderTrajectory trajectory(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& v) {
  LeaderTrajectory L;
  L.resize(static_cast<Eigen::Index>(p.size()));
  for (size_t j = 0; j < p.size(); ++j) L.set(static_cast<Eigen::Index>(j), p[j], v[j]);
  return L;
}
}  // namespace

TEST(Formation, RotatingTheLeaderVelocityRotatesTheDesiredPositions) {
  const Eigen::Vector3d pL(5, -2, 10);
  const Eigen::Vector3d o(-3, 2, 0.5);
  const Eigen::Vector2d v0(1.5, 0.0);
  const Eigen::Vector3d p0 = formation_point(pL, formation_tangent(v0, {1, 0}, 0.2), o);
  for (double a : {0.3, 1.7, -2.9, M_PI}) {
    const Eigen::Vector2d v = rot(v0, a);
    const Eigen::Vector3d p = formation_point(pL, formation_tangent(v, v.normalized(), 0.2), o);
    const Eigen::Vector2d expect = pL.head<2>() + rot(p0.head<2>() - pL.head<2>(), a);
    EXPECT_LT((p.head<2>() - expect).norm(), 1e-12) << "angle " << a;
    EXPECT_DOUBLE_EQ(p.z(), pL.z() + o.z());
  }
}

TEST(Formation, TangentFallsBackToThePathAtLowSpeedOrWhenReversed) {
  const Eigen::Vector2d path(0, 1);
  EXPECT_EQ(formation_tangent({0.05, 0.0}, path, 0.2), path);    // too slow
  EXPECT_EQ(formation_tangent({0.0, -1.0}, path, 0.2), path);    // overshoot backwards
  EXPECT_LT((formation_tangent({0.5, 0.5}, path, 0.2) - Eigen::Vector2d(1, 1).normalized()).norm(), 1e-15);
}

TEST(Formation, PatternChangeBlendsSmoothlyFromOldToNew) {
  const FormationSchedule s = two_patterns();
  EXPECT_EQ(s.offset(1, 9.99), Eigen::Vector3d(-3, 3, 0));
  EXPECT_LT((s.offset(1, 12.0) - Eigen::Vector3d(-3, 0, 0)).norm(), 1e-12);  // half way
  EXPECT_EQ(s.offset(1, 14.0), Eigen::Vector3d(-3, -3, 0));
  EXPECT_TRUE(s.changing(11.0));
  EXPECT_FALSE(s.changing(14.5));
  EXPECT_THROW(FormationSchedule({}, "x", {}), std::invalid_argument);
}

TEST(Formation, ReferencesOnAStraightLineAreTheOffsetsAndTheLeaderVelocity) {
  const FormationSchedule s = two_patterns();
  std::vector<Eigen::Vector3d> p, v;
  std::vector<Eigen::Vector2d> t;
  for (int j = 0; j <= 10; ++j) {
    p.emplace_back(2.0 * 0.1 * j, 0, 10);
    v.emplace_back(2.0, 0, 0);
    t.emplace_back(1, 0);
  }
  std::vector<FormationRefMsg> refs(1);
  refs[0].follower_id = 2;
  generate_references(trajectory(p, v), t, 0.0, 0.1, s, &refs);
  for (int j = 0; j <= 10; ++j) {
    EXPECT_LT((refs[0].p_W[j] - (p[j] + Eigen::Vector3d(-3, -3, 1))).norm(), 1e-12);
    EXPECT_LT((refs[0].v_W[j] - v[j]).norm(), 1e-12);
  }
}

TEST(Formation, ReferencesBlendSampleBySampleThroughAPatternChange) {
  // The horizon from t0 = 9 s spans the change at 10-14 s: each sample takes the offset of
  // its own time.
  const FormationSchedule s = two_patterns();
  std::vector<Eigen::Vector3d> p, v;
  std::vector<Eigen::Vector2d> t;
  for (int j = 0; j <= 60; ++j) {
    p.emplace_back(0.1 * j, 0, 10);
    v.emplace_back(1.0, 0, 0);
    t.emplace_back(1, 0);
  }
  std::vector<FormationRefMsg> refs(2);
  refs[0].follower_id = 1;
  refs[1].follower_id = 2;
  generate_references(trajectory(p, v), t, 9.0, 0.1, s, &refs);
  for (const FormationRefMsg& r : refs)
    for (int j = 0; j <= 60; ++j)
      EXPECT_LT((r.p_W[j] - (p[j] + s.offset(r.follower_id, 9.0 + 0.1 * j))).norm(), 1e-12)
          << "follower " << r.follower_id << " sample " << j;
}

TEST(Formation, ReferenceVelocityOnACircleIsTheDerivativeOfThePosition) {
  // Leader on a circle of radius 10 at 2 m/s; desired velocities against finite differences.
  const FormationSchedule s = two_patterns();
  const double R = 10, V = 2, dt = 0.02;
  std::vector<Eigen::Vector3d> p, v;
  std::vector<Eigen::Vector2d> t;
  for (int j = 0; j <= 100; ++j) {
    const double a = V / R * j * dt;
    p.emplace_back(R * std::sin(a), R * (1 - std::cos(a)), 5);
    v.emplace_back(V * std::cos(a), V * std::sin(a), 0);
    t.push_back(v.back().head<2>().normalized());
  }
  std::vector<FormationRefMsg> refs(1);
  refs[0].follower_id = 1;
  generate_references(trajectory(p, v), t, 0.0, dt, s, &refs);
  for (int j = 1; j < 100; ++j) {
    const Eigen::Vector3d fd = (refs[0].p_W[j + 1] - refs[0].p_W[j - 1]) / (2 * dt);
    EXPECT_LT((refs[0].v_W[j] - fd).norm(), 1e-3) << j;
  }
  // Positions by the written-out rotation equal equation (1) through formation_point.
  for (int j = 0; j <= 100; ++j)
    EXPECT_LT((refs[0].p_W[j] - formation_point(p[j], t[j], s.offset(1, j * dt))).norm(), 1e-12) << j;
}

TEST(Consensus, DrivesFollowerErrorsToAgreementOnAConnectedGraph) {
  // A path graph 1-2-3-4; each follower's error relaxes towards its shifted reference:
  // e_i <- e_i + alpha c_i (the closed tracking loop's effect on the error).
  ConsensusParams p;
  p.gain = 0.5;
  p.all_to_all = false;
  p.neighbours = {{1, {2}}, {2, {1, 3}}, {3, {2, 4}}, {4, {3}}};
  std::vector<VehicleStateMsg> s(4);
  const double init[4][2] = {{1.0, 0.0}, {-2.0, 0.5}, {0.3, -1.0}, {0.7, 2.5}};
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int i = 0; i < 4; ++i) {
    s[i].vehicle_id = i + 1;
    s[i].formation_error_m << init[i][0], init[i][1], 0;
    mean += s[i].formation_error_m.head<2>() / 4;
  }
  for (int k = 0; k < 400; ++k) {
    std::vector<Eigen::Vector2d> c(4);
    for (int i = 0; i < 4; ++i) {
      Inbox in;
      for (int j = 0; j < 4; ++j)
        if (j != i) in.states.push_back(&s[j]);
      c[i] = consensus_correction(i + 1, s[i].formation_error_m.head<2>(), s[i].p_W, in, p);
    }
    for (int i = 0; i < 4; ++i) s[i].formation_error_m.head<2>() += 0.3 * c[i];
  }
  for (int i = 0; i < 4; ++i)
    EXPECT_LT((s[i].formation_error_m.head<2>() - mean).norm(), 1e-6) << "follower " << i + 1;
}

TEST(Consensus, IgnoresTheLeaderNonNeighboursAndItself) {
  ConsensusParams p;
  p.gain = 1.0;
  p.all_to_all = false;
  p.neighbours = {{1, {2}}};
  p.max_difference_m = 10.0;
  VehicleStateMsg leader, two, three;
  leader.role = Role::Leader;
  leader.vehicle_id = 0;
  leader.formation_error_m << 9, 9, 0;
  two.vehicle_id = 2;
  two.formation_error_m << 1, 0, 0;
  three.vehicle_id = 3;
  three.formation_error_m << 0, 7, 0;
  Inbox in;
  in.states = {&leader, &two, &three};
  EXPECT_EQ(consensus_correction(1, Eigen::Vector2d::Zero(), Eigen::Vector3d::Zero(), in, p), Eigen::Vector2d(1, 0));
}

TEST(Consensus, ClipsEachDifferenceAndSkipsNeighboursNotTracking) {
  ConsensusParams p;
  p.gain = 0.5;
  p.max_difference_m = 0.5;
  VehicleStateMsg far, near, hovering;
  far.vehicle_id = 2;
  far.formation_error_m << 16, 0, 0;      // a straggler: clipped to 0.5 m
  near.vehicle_id = 3;
  near.formation_error_m << 0, 0.2, 0;    // inside the clip: as in equation (3)
  hovering.vehicle_id = 4;
  hovering.mode = Mode::Hover;
  hovering.formation_error_m << -5, -5, 0;  // not trying to hold its slot: ignored
  Inbox in;
  in.states = {&far, &near, &hovering};
  const Eigen::Vector2d c = consensus_correction(1, Eigen::Vector2d::Zero(), Eigen::Vector3d::Zero(), in, p);
  EXPECT_NEAR((c - 0.5 * Eigen::Vector2d(0.5, 0.2)).norm(), 0.0, 1e-15);
}

TEST(Reference, SmoothMoveCoversTheDistanceWithinTheAccelerationLimit) {
  for (double D : {0.5, 6.0, 100.0}) {
    const SmoothMove m = SmoothMove::plan(D, 2.0, 0.5);
    EXPECT_NEAR(m.at(m.duration_s).s, D, 1e-12);
    double peak = 0;
    for (double t = 0; t <= m.duration_s; t += 0.001) {
      const auto a = m.at(t), b = m.at(t + 1e-6);
      EXPECT_NEAR((b.s - a.s) / 1e-6, a.speed, 1e-4);
      peak = std::max(peak, std::abs(a.accel));
      EXPECT_LE(a.speed, 2.0 + 1e-12);
    }
    EXPECT_LE(peak, 0.5 + 1e-9);
  }
}

TEST(Reference, RoundedPathIsContinuousWithTheRightLength) {
  PathParams pp;
  pp.waypoints_m = {{0, 0}, {50, 0}, {50, 50}};
  pp.default_turn_radius_m = 8.0;
  const PathReference path(pp);
  EXPECT_NEAR(path.length_m(), 100 - 2 * 8.0 + 8.0 * M_PI / 2, 1e-9);
  // Arc midpoint is the pass point of the corner: R (sqrt 2 - 1) from the waypoint.
  EXPECT_NEAR((path.pass_points()[1] - Eigen::Vector2d(50, 0)).norm(), 8.0 * (std::sqrt(2.0) - 1), 1e-9);
  PathSample prev = path.at(0);
  for (double t = 0.01; t < path.end_time_s(); t += 0.01) {
    const PathSample s = path.at(t);
    EXPECT_LT((s.p_W - prev.p_W).norm(), 2.0 * 0.01 + 1e-9);
    EXPECT_LT((s.tangent_W - prev.tangent_W).norm(), 2.0 * 0.01 / 8.0 + 1e-9);
    EXPECT_LT(((s.p_W - prev.p_W) / 0.01 - 0.5 * (s.v_W + prev.v_W)).norm(), 1e-3);
    prev = s;
  }
  EXPECT_LT((path.at(1e6).p_W - Eigen::Vector2d(50, 50)).norm(), 1e-9);
}

TEST(Reference, BadPathsAreRejected) {
  PathParams pp;
  pp.waypoints_m = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  pp.default_turn_radius_m = 6.0;  // two 6 m turns on a 10 m leg overlap
  EXPECT_THROW(PathReference{pp}, std::invalid_argument);
  pp.waypoints_m = {{0, 0}, {10, 0}, {0, 0}};  // U-turn
  pp.default_turn_radius_m = 2.0;
  EXPECT_THROW(PathReference{pp}, std::invalid_argument);
  pp.waypoints_m = {{0, 0}, {0, 0}};
  EXPECT_THROW(PathReference{pp}, std::invalid_argument);
}

TEST(Reference, AltitudeProfileReachesEachTargetAndHolds) {
  AltitudeParams ap;
  ap.initial_m = 10;
  ap.segments = {{false, 20, 1.0, 0}, {true, 0, 0, 5}, {false, 12, 2.0, 0}};
  const AltitudeProfile prof(ap);
  EXPECT_NEAR(prof.at(0).z_m, 10, 1e-12);
  EXPECT_NEAR(prof.at(prof.end_time_s()).z_m, 12, 1e-12);
  const double t_hold = SmoothMove::plan(10, 1.0, 0.5).duration_s + 2.5;
  EXPECT_NEAR(prof.at(t_hold).z_m, 20, 1e-12);
  EXPECT_TRUE(prof.at(t_hold).holding);
  EXPECT_NEAR(prof.at(SmoothMove::plan(10, 1.0, 0.5).duration_s / 2).vz_mps, 1.0, 1e-12);
}
