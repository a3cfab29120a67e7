// Collision avoidance (control/avoidance.hpp): the warning condition over a table of
// geometries, mirror symmetry, silence when diverging or far, the head-on case resolved,
// the magnitude within the tilt-limited acceleration, the deadlock rule, and the side
// chosen again once the relative velocity is known to have crossed the line of sight.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "skein/control/avoidance.hpp"

using namespace skein;
using V2 = Eigen::Vector2d;

namespace {
constexpr double kAmax = 9.81 * 0.36397023426620234;  // g tan(20 deg)

AvoidanceParams params() {
  AvoidanceParams p;
  p.enabled = true;
  return p;
}

VehicleStateMsg state(int id, V2 p, V2 v, std::int64_t step = 0) {
  VehicleStateMsg m;
  m.vehicle_id = id;
  m.step = step;
  m.p_W << p, 10;
  m.v_W << v, 0;
  return m;
}
}  // namespace

TEST(Avoidance, WarningConditionOverATableOfGeometries) {
  struct Row {
    const char* what;
    V2 pi, vi, pj, vj;
    bool warning;
  } rows[] = {
      {"closing head-on inside caution", {0, 0}, {1, 0}, {2, 0}, {-1, 0}, true},
      {"opening head-on", {0, 0}, {-1, 0}, {2, 0}, {1, 0}, false},
      {"closing, miss 0.5 m (inside the cone)", {0, 0}, {1, 0}, {2.5, 0.5}, {0, 0}, true},
      {"closing, miss 1.5 m (outside the cone)", {0, 0}, {1, 0}, {2.5, 1.5}, {0, 0}, false},
      {"closing head-on, beyond caution radius", {0, 0}, {1, 0}, {5, 0}, {-1, 0}, false},
      {"same velocity (no relative motion)", {0, 0}, {1, 0}, {2, 0}, {1, 0}, false},
      {"crossing at 90 degrees, meeting", {0, 0}, {1, 0}, {1.5, -1.5}, {0, 1}, true},
  };
  const AvoidanceParams p = params();
  for (const Row& r : rows) {
    const Encounter e = assess(r.pi, r.vi, r.pj, r.vj, p);
    EXPECT_EQ(e.warning, r.warning) << r.what;
    EXPECT_NEAR(e.range_m, (r.pj - r.pi).norm(), 1e-12) << r.what;
  }
}

TEST(Avoidance, EncounterQuantitiesMatchClosedForms) {
  // i at rest, j passing at 1.0 m/s along +x with its closest approach 0.6 m above i.
  const Encounter e = assess({0, 0}, {0, 0}, {-2.0, 0.6}, {1.0, 0}, params());
  const double rho = std::hypot(2.0, 0.6);
  EXPECT_NEAR(e.range_m, rho, 1e-12);
  EXPECT_NEAR(e.closing_mps, 2.0 / rho, 1e-12);      // V = (-1, 0), r^ = (-2, 0.6)/rho
  EXPECT_NEAR(e.miss_m, 0.6, 1e-12);
  EXPECT_NEAR(e.time_to_closest_s, 2.0, 1e-12);      // rho V_c / |V|^2
  EXPECT_NEAR(e.cone_half_angle_rad, std::asin(1.0 / rho), 1e-12);
  EXPECT_TRUE(e.warning);
}

TEST(Avoidance, SwappingTheVehiclesMirrorsTheCommands) {
  const AvoidanceParams p = params();
  for (const auto& [pi, vi, pj, vj] : std::vector<std::array<V2, 4>>{
           {V2(0, 0), V2(1, 0.1), V2(2.5, 0.4), V2(-0.5, 0)},
           {V2(1, 1), V2(0, -1), V2(0.2, -1.0), V2(0.6, 0.3)},
           {V2(0, 0), V2(1, 0), V2(1.5, -1.5), V2(0, 1)}}) {
    const Encounter eij = assess(pi, vi, pj, vj, p), eji = assess(pj, vj, pi, vi, p);
    ASSERT_TRUE(eij.warning && eji.warning);
    EXPECT_EQ(classify(eij, p).sign, classify(eji, p).sign);
    const V2 ai = avoidance_accel(eij, classify(eij, p).sign, p, kAmax);
    const V2 aj = avoidance_accel(eji, classify(eji, p).sign, p, kAmax);
    EXPECT_GT(ai.norm(), 0.0);
    EXPECT_NEAR((ai + aj).norm(), 0.0, 1e-12) << "the pair must dodge apart";
    EXPECT_NEAR(ai.dot(eij.los_m), 0.0, 1e-12) << "perpendicular to the LOS";
  }
}

TEST(Avoidance, NoCommandWhenDivergingOrFar) {
  const CollisionAvoider av(params(), kAmax);
  AvoidanceLatches latches;
  const auto far = state(2, {10, 0}, {-1, 0});
  const auto opening = state(3, {0, 2}, {0, 1});
  const AvoidanceCommand c = av.step(1, {0, 0, 10}, {0, 0, 0}, {&far, &opening}, 0, 0.02, &latches);
  EXPECT_EQ(c.threats, 0);
  EXPECT_EQ(c.against, -1);
  EXPECT_EQ(c.accel_mps2, V2::Zero());
}

TEST(Avoidance, ExactHeadOnTurnsBothRightOfTheirLineOfSight) {
  const AvoidanceParams p = params();
  const Encounter e1 = assess({0, 0}, {1, 0}, {2, 0}, {-1, 0}, p);  // looking along +x
  const Encounter e2 = assess({2, 0}, {-1, 0}, {0, 0}, {1, 0}, p);  // looking along -x
  EXPECT_EQ(classify(e1, p).side, 0);
  const V2 a1 = avoidance_accel(e1, classify(e1, p).sign, p, kAmax);
  const V2 a2 = avoidance_accel(e2, classify(e2, p).sign, p, kAmax);
  EXPECT_LT(a1.y(), 0.0) << "right of +x is -y";
  EXPECT_GT(a2.y(), 0.0) << "right of -x is +y";
  EXPECT_NEAR(a1.x(), 0.0, 1e-12);
  EXPECT_NEAR((a1 + a2).norm(), 0.0, 1e-12);
}

TEST(Avoidance, CaseTableCoversEveryQuadrantAndSide) {
  const AvoidanceParams p = params();
  for (int q = 0; q < 4; ++q) {
    const double ang = M_PI / 4 + q * M_PI / 2;  // LOS in quadrant q + 1
    const V2 u(std::cos(ang), std::sin(ang)), left(-u.y(), u.x());
    for (int side : {-1, 1}) {
      const V2 V = u + side * 0.2 * left;  // leaning to that side, inside the cone at 2 m
      const Encounter e = assess({0, 0}, V, 2.0 * u, {0, 0}, p);
      const AvoidanceCase c = classify(e, p);
      EXPECT_EQ(c.los_quadrant, q + 1);
      EXPECT_EQ(c.side, side);
      EXPECT_EQ(c.sign, side) << "pushes V further to the side it leans to";
      const V2 a = avoidance_accel(e, c.sign, p, kAmax);
      EXPECT_GT(side * a.dot(left), 0.0);
    }
  }
}

TEST(Avoidance, MagnitudeNeverExceedsTheTiltLimitedAcceleration) {
  const AvoidanceParams p = params();
  const CollisionAvoider av(p, kAmax);
  AvoidanceLatches latches;
  double largest = 0.0;
  for (double rho = 0.2; rho < 3.0; rho += 0.1)
    for (double speed = 0.1; speed < 8.0; speed *= 1.5) {
      const Encounter e = assess({0, 0}, {speed, 0.05}, {rho, 0}, {0, 0}, p);
      largest = std::max(largest, avoidance_accel(e, 1, p, kAmax).norm());
    }
  EXPECT_LE(largest, kAmax + 1e-12);
  EXPECT_NEAR(largest, kAmax, 1e-9) << "inside the safe radius the command saturates";
  // Several simultaneous threats: the sum is capped too.
  const auto a = state(2, {1.2, 0.1}, {-2, 0}), b = state(3, {0.1, 1.2}, {0, -2}), c = state(4, {-1.2, 0.1}, {2, 0});
  const AvoidanceCommand cmd = av.step(1, {0, 0, 10}, {0, 0, 0}, {&a, &b, &c}, 0, 0.02, &latches);
  EXPECT_EQ(cmd.threats, 3);
  EXPECT_LE(cmd.accel_mps2.norm(), kAmax + 1e-12);
}

TEST(Avoidance, TheHigherIdConformsToTheLowerIdsSide) {
  // Vehicle 2 sees a geometry that would send it the same way as vehicle 1 already goes.
  AvoidanceParams p = params();
  const CollisionAvoider av2(p, kAmax);
  AvoidanceLatches latches;
  VehicleStateMsg one = state(1, {0, 1.0}, {0, -1});
  const Encounter e = assess({0, 0}, {0, 0}, {0, 1.0}, {0, -1}, p);
  const V2 mine = avoidance_accel(e, classify(e, p).sign, p, kAmax);
  one.avoiding_id = 2;
  one.avoid_accel_mps2 = mine;  // same side as vehicle 2 would pick: a mirror-image deadlock
  const AvoidanceCommand c = av2.step(2, {0, 0, 10}, {0, 0, 0}, {&one}, 0, 0.02, &latches);
  ASSERT_EQ(c.threats, 1);
  EXPECT_LT(c.accel_mps2.dot(one.avoid_accel_mps2), 0.0) << "vehicle 2 flips to the other side";
  // And keeps the flipped side for the rest of the encounter.
  one.avoiding_id = -1;
  const AvoidanceCommand later = av2.step(2, {0, 0, 10}, {0, 0, 0}, {&one}, 0, 0.02, &latches);
  EXPECT_LT(later.accel_mps2.dot(mine), 0.0);
}

TEST(Avoidance, AVehicleAboveOrBelowOutsideTheSafeRadiusIsNoThreat) {
  // Head-on in the horizontal plane; the other vehicle 2 m above (no threat), 0.5 m above
  // (a threat), and 2 m above but descending onto our level by the closest approach (a threat).
  const CollisionAvoider av(params(), kAmax);
  auto at = [](double dz, double vz) {
    VehicleStateMsg m = state(2, {2.5, 0}, {-1, 0});
    m.p_W.z() += dz;
    m.v_W.z() = vz;
    return m;
  };
  for (const auto& [dz, vz, threat] : {std::tuple{2.0, 0.0, false}, {-2.0, 0.0, false}, {0.5, 0.0, true},
                                       {2.0, -1.6, true}}) {
    AvoidanceLatches latches;
    const VehicleStateMsg o = at(dz, vz);
    const AvoidanceCommand c = av.step(1, {0, 0, 10}, {1, 0, 0}, {&o}, 0, 0.02, &latches);
    EXPECT_EQ(c.threats, threat ? 1 : 0) << "dz " << dz << " vz " << vz;
  }
}

TEST(Avoidance, TheSideIsChosenAgainOnceTheRelativeVelocityCrossesTheLineOfSight) {
  // The other ahead and to the right: moving -y the vehicle warns and passes right of the
  // LOS (s = -1). Then its course turns toward +x, beyond the tie angle left of the LOS
  // (lambda = +30 deg) but still inside the widened cone: pushed right, it would cross the
  // LOS and go around the other's far side. It pushes left, away from the LOS, instead,
  // when the other's sample is fresh.
  const AvoidanceParams p = params();
  const CollisionAvoider av(p, kAmax);
  AvoidanceLatches latches;
  const VehicleStateMsg other = state(2, {0.5, -2.0}, {0, 0});
  const V2 los = V2(0.5, -2.0).normalized(), left(-los.y(), los.x());
  const AvoidanceCommand first = av.step(1, {0, 0, 10}, {0, -1, 0}, {&other}, 0, 0.02, &latches);
  ASSERT_EQ(first.threats, 1);
  EXPECT_LT(first.accel_mps2.dot(left), 0.0) << "V right of the LOS: it passes right";
  const double turned = std::atan2(los.y(), los.x()) + 30.0 * M_PI / 180.0;
  const Eigen::Vector3d v(std::cos(turned), std::sin(turned), 0.0);
  const Encounter e = assess({0, 0}, v.head<2>(), other.p_W.head<2>(), {0, 0}, p);
  ASSERT_NEAR(e.lambda_rad, 30.0 * M_PI / 180.0, 1e-9);
  ASSERT_GT(avoidance_accel(e, +1, p, kAmax).norm(), 0.0) << "inside the widened cone: a command";
  AvoidanceLatches stale = latches;
  const AvoidanceCommand second = av.step(1, {0, 0, 10}, v, {&other}, 0, 0.02, &latches);
  ASSERT_EQ(second.threats, 1);
  EXPECT_GT(second.accel_mps2.dot(left), 0.0) << "V left of the LOS now: it passes left";
  EXPECT_NEAR((second.accel_mps2 - avoidance_accel(e, +1, p, kAmax)).norm(), 0.0, 1e-12);
  // The same V from a sample 0.5 s old: the other may have turned it by a_max 0.5 s =
  // 1.8 m/s, more than |V|. Which side V is on is not known, and the side chosen stands.
  const AvoidanceCommand old = av.step(1, {0, 0, 10}, v, {&other}, 25, 0.02, &stale);
  ASSERT_EQ(old.threats, 1);
  EXPECT_LT(old.accel_mps2.dot(left), 0.0) << "a stale V does not choose the side again";
}
