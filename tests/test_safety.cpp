// The safety filter's core (control/safety.hpp) against oracles:
//   - the QP's exact projection against its optimality certificate (KKT: feasible, and the
//     step back to the target a non-negative combination of the active normals);
//   - the barrier against its closed form (a head-on pair: h = 0 exactly at the stopping
//     distance) and its derivative against finite differences along a trajectory;
//   - forward invariance on the model it is proved for: double integrators |a| <= alpha,
//     many bodies crossing at once, each filtering with its half; no pair closer than the
//     barrier's radius, at any of many seeds;
//   - the filter passes a command that keeps every barrier unchanged, bit for bit;
//   - the lower priority of a symmetric jam escapes vertically;
//   - plans and promises: who is judged, by which bound, and who takes what of a constraint
//     (docs/avoidance.md, "Plans" and "Promises").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "skein/control/motion_promise.hpp"
#include "skein/control/plan_tube.hpp"
#include "skein/control/safety.hpp"
#include "skein/plant/random.hpp"

using namespace skein;
using skein::HalfSpace;
using Eigen::Vector3d;

namespace {

/// The KKT certificate of min |w - target|^2 over the half-spaces and the ball: w is
/// feasible and target - w is a non-negative combination of the normals of the constraints
/// active at w (n_k, and w itself for the ball). Searched over every subset of the active
/// normals, so that degenerate vertices are certified too.
bool certified_optimal(const std::vector<HalfSpace>& hs, double radius, const Vector3d& target, const Vector3d& w) {
  for (const HalfSpace& h : hs)
    if (h.n.dot(w) > h.b + 1e-9) return false;
  if (w.norm() > radius + 1e-9) return false;
  std::vector<Vector3d> normals;
  for (const HalfSpace& h : hs)
    if (std::abs(h.n.dot(w) - h.b) < 1e-7) normals.push_back(h.n);
  if (std::abs(w.norm() - radius) < 1e-7) normals.push_back(w);
  const Vector3d g = target - w;
  const size_t n = normals.size();
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    Eigen::MatrixXd A(3, 0);
    for (size_t k = 0; k < n; ++k)
      if (mask & (1u << k)) {
        A.conservativeResize(3, A.cols() + 1);
        A.col(A.cols() - 1) = normals[k];
      }
    if (A.cols() == 0) {
      if (g.norm() < 1e-7) return true;
      continue;
    }
    const Eigen::VectorXd lambda = A.colPivHouseholderQr().solve(g);
    if ((A * lambda - g).norm() < 1e-7 && lambda.minCoeff() >= -1e-9) return true;
  }
  return false;
}

skein::SafetyParams params() {
  skein::SafetyParams p;
  p.radius_m = 1.0;
  p.buffer_m = 0.0;
  return p;
}

}  // namespace

TEST(SafetyQp, TheProjectionCarriesItsOptimalityCertificate) {
  plant::Rng r(7);
  int feasible = 0;
  for (int c = 0; c < 400; ++c) {
    const int m = 1 + static_cast<int>(r.uniform() * 8);
    const double radius = 3.0;
    // Every half-space holds a known point, so the set is not empty.
    const Vector3d inside(r.uniform() * 2 - 1, r.uniform() * 2 - 1, r.uniform() * 2 - 1);
    std::vector<HalfSpace> hs;
    for (int k = 0; k < m; ++k) {
      const Vector3d n = Vector3d(r.normal(), r.normal(), r.normal()).normalized();
      hs.push_back(HalfSpace{n, n.dot(inside) + 0.5 * r.uniform()});
    }
    const Vector3d target = 4.0 * Vector3d(r.normal(), r.normal(), r.normal());
    Vector3d w;
    ASSERT_TRUE(skein::project_into(hs.data(), m, radius, target, &w)) << "case " << c;
    EXPECT_TRUE(certified_optimal(hs, radius, target, w)) << "case " << c;
    for (const HalfSpace& h : hs) EXPECT_LE(h.n.dot(w), h.b + 1e-9);
    EXPECT_LE(w.norm(), radius + 1e-9);
    ++feasible;
  }
  EXPECT_EQ(feasible, 400);
}

TEST(SafetyQp, ContradictoryHalfSpacesAreInfeasible) {
  const Vector3d x = Vector3d::UnitX();
  const HalfSpace hs[2] = {{x, -1.0}, {-x, -1.0}};  // x <= -1 and x >= 1
  Vector3d w = Vector3d::Constant(7.0);
  EXPECT_FALSE(skein::project_into(hs, 2, 5.0, Vector3d::Zero(), &w));
  EXPECT_EQ(w, Vector3d::Constant(7.0)) << "left unchanged";
  const HalfSpace beyond[1] = {{x, -6.0}};  // outside the ball of radius 5
  EXPECT_FALSE(skein::project_into(beyond, 1, 5.0, Vector3d::Zero(), &w));
}

TEST(SafetyBarrier, HeadOnIsZeroExactlyAtTheStoppingDistance) {
  const skein::SafetyParams p = params();
  const double A = 3.0, v = 2.0;
  const double stop = v * v / (2 * A);  // relative deceleration A from closing speed v
  const Vector3d dv(-v, 0, 0);           // i moves toward j (j at the origin)
  const auto at = [&](double d) {
    return skein::pair_barrier(Vector3d(d, 0, 0), dv, 0.0, 0.0, A, 0.5, Vector3d::Zero(), p, 1.5).h;
  };
  EXPECT_NEAR(at(p.radius_m + stop), 0.0, 1e-12);
  EXPECT_GT(at(p.radius_m + stop + 0.01), 0.0);
  EXPECT_LT(at(p.radius_m + stop - 0.01), 0.0);
  // A ball of radius r and a velocity doubt sigma cost exactly their share.
  const double r = 0.3, sigma = 0.5;
  const double h = skein::pair_barrier(Vector3d(p.radius_m + r + 0.8, 0, 0), dv, r, sigma, A, 0.5, Vector3d::Zero(), p, 1.5).h;
  EXPECT_NEAR(h, std::sqrt(2 * A * 0.8) - v - sigma, 1e-12);
}

TEST(SafetyBarrier, DerivativeMatchesFiniteDifferences) {
  // h' = A d' / sqrt(2 A delta) + vt^2 / d + n . (a_i - a_j): the constraint's c is
  // gamma h^3 + that expression without the acceleration term, so along any motion
  // h' + gamma h^3 = c + n . da, which is -(a . da) + c with a = -n.
  skein::SafetyParams p = params();
  p.gamma = 1.7;
  plant::Rng r(11);
  for (int c = 0; c < 50; ++c) {
    const double A = 1 + 3 * r.uniform();
    Vector3d dp(3 + 3 * r.uniform(), r.normal(), 0.5 * r.normal()), dv(r.normal(), r.normal(), 0.3 * r.normal());
    const Vector3d da(r.normal(), r.normal(), r.normal());
    const double eps = 1e-6;
    auto h_at = [&](double t) {
      return skein::pair_barrier(dp + dv * t + 0.5 * da * t * t, dv + da * t, 0.0, 0.0, A, 1.0, Vector3d::Zero(), p, 1.0).h;
    };
    const double fd = (h_at(eps) - h_at(-eps)) / (2 * eps);
    const skein::PairBarrier b = skein::pair_barrier(dp, dv, 0.0, 0.0, A, 1.0, Vector3d::Zero(), p, 1.0);
    ASSERT_FALSE(b.inside);
    EXPECT_NEAR(fd + p.gamma * b.h * b.h * b.h, b.b - b.a.dot(da), 1e-5) << "case " << c;
  }
}

namespace {
/// N double integrators, each flying to its goal under a saturated PD and filtering with
/// its half of every pair; positions and velocities exchanged every step (age one period).
double fly_double_integrators(std::vector<Vector3d> p, const std::vector<Vector3d>& goal, double alpha,
                              const skein::SafetyParams& sp, double T_s, int* fallbacks) {
  const int n = static_cast<int>(p.size());
  std::vector<Vector3d> v(n, Vector3d::Zero()), a(n, Vector3d::Zero());
  skein::SafetyBounds b;
  b.accel_mps2 = alpha;
  b.lag_s = 0.0;
  const double dt = 0.005;
  b.period_s = dt;
  const skein::SafetyFilter f(sp, b);
  std::vector<skein::SafetyMemory> mem(n);
  double closest = 1e9;
  for (double t = 0; t < T_s; t += dt) {
    std::vector<skein::SafetyNeighbour> nb(n);
    for (int i = 0; i < n; ++i) {
      nb[i].id = i;
      nb[i].priority = i;
      nb[i].p_W = p[i];
      nb[i].v_W = v[i];
      nb[i].a_W = Vector3d::Zero();
      nb[i].age_s = dt;
    }
    std::vector<Vector3d> u(n);
    for (int i = 0; i < n; ++i) {
      Vector3d nominal = 2.0 * (goal[i] - p[i]) - 2.5 * v[i];
      if (nominal.norm() > alpha) nominal *= alpha / nominal.norm();
      skein::SafetySelf self;
      self.id = i;
      self.priority = i;
      self.p_W = p[i];
      self.v_W = v[i];
      const skein::SafetyOutcome o = f.filter(self, nominal, nb, &mem[i]);
      if (o.state == skein::SafetyState::Fallback) ++*fallbacks;
      u[i] = o.accel_mps2;
      if (u[i].norm() > alpha * (1 + 1e-9)) u[i] *= alpha / u[i].norm();  // the airframe's bound
    }
    for (int i = 0; i < n; ++i) {
      p[i] += v[i] * dt + 0.5 * u[i] * dt * dt;
      v[i] += u[i] * dt;
    }
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) closest = std::min(closest, (p[i] - p[j]).norm());
  }
  return closest;
}
}  // namespace

TEST(SafetyInvariance, ManyDoubleIntegratorsCrossingAtOnceKeepTheRadiusWhileFeasible) {
  // Antipodal swaps on a circle of radius 4 m (everyone through the centre) and random
  // crossings, 2 to 12 bodies, in the plane and in 3-D. The guarantee holds while every QP
  // is feasible: those cases must keep the radius; the others are counted and reported.
  skein::SafetyParams sp = params();
  sp.vertical_escape = false;  // the guarantee does not lean on it
  plant::Rng r(3);
  int inside = 0, outside = 0;
  double closest_inside = 1e9, closest_outside = 1e9;
  for (int c = 0; c < 60; ++c) {
    const int n = 2 + c % 11;
    std::vector<Vector3d> p, goal;
    for (int i = 0; i < n; ++i) {
      if (c % 2 == 0) {
        const double th = 2 * M_PI * i / n;
        p.emplace_back(4 * std::cos(th), 4 * std::sin(th), 0.0);
        goal.push_back(-p.back());
      } else {
        // Random starts and goals at least 2.5 m apart from one another.
        auto draw = [&](std::vector<Vector3d>* set) {
          for (;;) {
            const Vector3d q(10 * r.uniform() - 5, 10 * r.uniform() - 5, c % 4 == 1 ? 0.0 : 4 * r.uniform() - 2);
            bool ok = true;
            for (const Vector3d& o : *set) ok = ok && (o - q).norm() > 2.5;
            if (ok) return q;
          }
        };
        p.push_back(draw(&p));
        goal.push_back(draw(&goal));
      }
    }
    int fallbacks = 0;
    const double closest = fly_double_integrators(p, goal, 3.5, sp, 12.0, &fallbacks);
    if (fallbacks == 0) {
      ++inside;
      closest_inside = std::min(closest_inside, closest);
      EXPECT_GE(closest, sp.radius_m - 1e-3) << "case " << c << " with " << n << " bodies, every QP feasible";
    } else {
      ++outside;
      closest_outside = std::min(closest_outside, closest);
    }
  }
  std::printf("double integrators: %d cases inside the conditions (closest %.3f m), %d with an infeasible step "
              "(closest %.3f m)\n", inside, closest_inside, outside, closest_outside);
  EXPECT_GE(inside, 45) << "most cases stay feasible";
  EXPECT_GE(closest_outside, 0.9 * sp.radius_m) << "the fallback still brakes";
}

TEST(SafetyFilter, AKeptCommandPassesUnchanged) {
  const skein::SafetyParams sp = params();
  skein::SafetyBounds b;
  const skein::SafetyFilter f(sp, b);
  skein::SafetySelf self;
  self.id = 0;
  std::vector<skein::SafetyNeighbour> nb(1);
  nb[0].id = 1;
  nb[0].p_W = Vector3d(6, 0, 0);  // far, still
  skein::SafetyMemory mem;
  const Vector3d u(2.9, -4.1, 7.3);  // beyond the bound: the bound is the inner loop's business
  const skein::SafetyOutcome o = f.filter(self, u, nb, &mem);
  EXPECT_EQ(o.state, skein::SafetyState::Idle);
  EXPECT_EQ(o.accel_mps2, u);
  EXPECT_EQ(o.change_mps2, Vector3d::Zero());
  EXPECT_EQ(o.considered, 1);
}

TEST(SafetyFilter, TheLowerPriorityOfASymmetricJamEscapesVertically) {
  skein::SafetyParams sp = params();
  skein::SafetyBounds b;
  const skein::SafetyFilter f(sp, b);
  std::vector<skein::SafetyNeighbour> nb(2);
  for (int i = 0; i < 2; ++i) {
    nb[i].id = i;
    nb[i].priority = i;
    nb[i].p_W = Vector3d(i == 0 ? -0.8 : 0.8, 0, 10);
    nb[i].v_W = Vector3d(i == 0 ? 1.0 : -1.0, 0, 0);
    nb[i].age_s = b.period_s;
  }
  for (int i = 0; i < 2; ++i) {
    skein::SafetySelf self;
    self.id = i;
    self.priority = i;
    self.p_W = nb[i].p_W;
    self.v_W = nb[i].v_W;
    skein::SafetyMemory mem;
    const skein::SafetyOutcome o = f.filter(self, Vector3d(i == 0 ? 2.0 : -2.0, 0, 0), nb, &mem);
    EXPECT_EQ(o.state, skein::SafetyState::Active);
    EXPECT_EQ(o.binding, 1 - i);
    EXPECT_LT(o.accel_mps2.x() * (i == 0 ? 1 : -1), 0.0) << "both brake";
    EXPECT_EQ(o.escaping, i == 1) << "only the lower priority escapes";
    if (i == 1) {
      EXPECT_GT(o.accel_mps2.z(), 0.0) << "upward, level with the other";
      EXPECT_DOUBLE_EQ(mem.escape_z_m, 10.0 + sp.layer_m);
    }
  }
}

// A binding constraint is no jam: a follower 1.2 m beside a higher-priority neighbour whose
// nominal command still gets most of its way does not escape; one that asks to close in
// and is stopped does. And an escape ends once the pair would be safe side by side (at
// rest 1.2 m apart: the barrier at one altitude is sqrt(2 A 0.05) = 0.6 m/s), though they
// are nearer horizontally than D + 0.25.
TEST(SafetyFilter, OnlyAJamEscapesAndAnEscapeEndsWhenSideBySideIsSafe) {
  const skein::SafetyParams sp = params();
  skein::SafetyBounds b;
  const skein::SafetyFilter f(sp, b);
  std::vector<skein::SafetyNeighbour> nb(1);
  nb[0].id = 0;
  nb[0].priority = 0;
  nb[0].p_W = Vector3d(0, 0, 10);
  nb[0].age_s = b.period_s;
  skein::SafetySelf self;
  self.id = 1;
  self.priority = 1;
  self.p_W = Vector3d(0, 1.2, 10);
  self.v_W = Vector3d(0, -0.3, 0);  // closing a little, as in a turn
  {
    skein::SafetyMemory mem;
    const Vector3d along(1.5, -0.1, 0);  // mostly along the line, a little toward the other
    const skein::SafetyOutcome o = f.filter(self, along, nb, &mem);
    EXPECT_EQ(o.state, skein::SafetyState::Active) << "the closing is braked";
    EXPECT_GT(o.accel_mps2.dot(along), skein::SafetyFilter::kJamProgress * along.squaredNorm());
    EXPECT_FALSE(o.escaping) << "most of the way is kept: no jam";
    EXPECT_EQ(mem.escape_from, -1);
  }
  {
    skein::SafetyMemory mem;
    const skein::SafetyOutcome o = f.filter(self, Vector3d(0, -2.0, 0), nb, &mem);  // straight at it
    EXPECT_TRUE(o.escaping) << "stopped: a jam";
    EXPECT_EQ(mem.escape_from, 0);
  }
  skein::SafetyMemory mem;
  mem.escape_from = 0;
  mem.escape_z_m = 11.5;
  self.v_W = Vector3d::Zero();
  self.p_W.z() = 10.8;  // on its way up, 1.2 m beside the other at rest
  const skein::SafetyOutcome o = f.filter(self, Vector3d::Zero(), nb, &mem);
  EXPECT_FALSE(o.escaping) << "safe side by side: back to its own altitude";
  EXPECT_EQ(mem.escape_from, -1);
}

namespace {
/// Vehicle 1 at y (m) closing on vehicle 0 at the origin (10 m up) at vy, fresh.
struct Pair {
  skein::SafetyParams sp = params();
  skein::SafetyBounds b;
  skein::SafetyFilter f{sp, b};
  std::vector<skein::SafetyNeighbour> nb = std::vector<skein::SafetyNeighbour>(1);
  skein::SafetySelf self;
  Pair(double y, double vy) {
    nb[0].id = 0;
    nb[0].p_W = Vector3d(0, 0, 10);
    nb[0].age_s = b.period_s;
    self.id = 1;
    self.p_W = Vector3d(0, y, 10);
    self.v_W = Vector3d(0, vy, 0);
  }
};
}  // namespace

TEST(SafetyPlans, APairHoldingPlansWhoseTubesStayApartIsNotConstrained) {
  Pair pair(1.2, -1.0);  // 1.2 m apart and closing at 1 m/s: without plans the barrier brakes this
  const skein::SafetyParams& sp = pair.sp;
  const skein::SafetyFilter& f = pair.f;
  std::vector<skein::SafetyNeighbour>& nb = pair.nb;
  skein::SafetySelf& self = pair.self;
  const Vector3d u(0.5, -1.0, 0.0);
  skein::SafetyMemory mem;
  const skein::SafetyOutcome judged = f.filter(self, u, nb, &mem);
  EXPECT_EQ(judged.state, skein::SafetyState::Active);
  // Both hold plans whose slots, less both tubes, stay the radius apart: exempt, bit for bit.
  self.holds_plan = nb[0].holds_plan = true;
  nb[0].plan_gap_m = sp.radius_m;
  const skein::SafetyOutcome exempt = f.filter(self, u, nb, &mem);
  EXPECT_EQ(exempt.state, skein::SafetyState::Idle);
  EXPECT_EQ(exempt.accel_mps2, u);
  EXPECT_EQ(exempt.exempt, 1);
  EXPECT_EQ(exempt.considered, 0);
  // A centimetre less, or either one off its plan: judged again.
  nb[0].plan_gap_m = sp.radius_m - 0.01;
  EXPECT_EQ(f.filter(self, u, nb, &mem).state, skein::SafetyState::Active);
  nb[0].plan_gap_m = sp.radius_m;
  nb[0].holds_plan = false;
  EXPECT_EQ(f.filter(self, u, nb, &mem).exempt, 0);
}

TEST(SafetyPlans, OffItsPlanAVehicleTakesTheWholeConstraintTowardOneHoldingItsOwn) {
  Pair pair(2.5, -1.5);
  const skein::SafetyFilter& f = pair.f;
  std::vector<skein::SafetyNeighbour>& nb = pair.nb;
  skein::SafetySelf& self = pair.self;
  const Vector3d u(0, -1.0, 0);  // toward it along the line of sight
  skein::SafetyMemory mem;
  // The constraint is on the line of sight (y here): the kept command's y component is
  // the half-space's bound, so the whole constraint keeps it smaller than a half.
  const double halves = f.filter(self, u, nb, &mem).accel_mps2.y();
  nb[0].holds_plan = true;  // it may be exempting this vehicle, which holds none
  const double whole = f.filter(self, u, nb, &mem).accel_mps2.y();
  nb[0].cooperative = false;
  const double silent = f.filter(self, u, nb, &mem).accel_mps2.y();
  EXPECT_GT(whole, halves) << "the whole constraint pushes back harder (less toward it)";
  EXPECT_EQ(whole, silent) << "as toward a neighbour that does not filter";
  self.holds_plan = self.settled = true;
  nb[0].cooperative = true;
  nb[0].plan_gap_m = 0.5;  // both hold, but their tubes meet: shared as before
  EXPECT_EQ(f.filter(self, u, nb, &mem).accel_mps2.y(), halves);
  // Back on its plan lately, it may still be taken for off it by a settled neighbour that
  // leaves it the whole: it takes the whole toward holders, and toward the unknown.
  self.settled = false;
  EXPECT_EQ(f.filter(self, u, nb, &mem).accel_mps2.y(), whole);
  nb[0].holds_plan = nb[0].known = false;
  EXPECT_EQ(f.filter(self, u, nb, &mem).accel_mps2.y(), whole);
  nb[0].known = true;  // known to be off its plan: shared
  EXPECT_EQ(f.filter(self, u, nb, &mem).accel_mps2.y(), halves);
}

TEST(SafetyPlans, ASettledHolderLeavesAKnownNeighbourOffItsPlanTheWholeUnlessItIsSqueezed) {
  Pair pair(1.8, -1.5);
  const skein::SafetyFilter& f = pair.f;
  std::vector<skein::SafetyNeighbour>& nb = pair.nb;
  skein::SafetySelf& self = pair.self;
  const Vector3d u(0, -1.0, 0);
  skein::SafetyMemory mem;
  ASSERT_EQ(f.filter(self, u, nb, &mem).state, skein::SafetyState::Active) << "judged, this pair brakes";
  self.holds_plan = self.settled = true;
  EXPECT_EQ(f.filter(self, u, nb, &mem).deferred, 0) << "a slot that crosses others does not give way";
  self.promising = true;
  const skein::SafetyOutcome left = f.filter(self, u, nb, &mem);
  EXPECT_EQ(left.accel_mps2, u) << "the neighbour off its plan takes the whole: nothing here";
  EXPECT_EQ(left.deferred, 1);
  EXPECT_EQ(left.considered, 0);
  nb[0].squeezed = true;  // its barriers were infeasible: it needs this half
  EXPECT_EQ(f.filter(self, u, nb, &mem).state, skein::SafetyState::Active);
  nb[0].squeezed = false;
  nb[0].known = false;  // too old to say what it does
  EXPECT_EQ(f.filter(self, u, nb, &mem).state, skein::SafetyState::Active);
  nb[0].known = true;
  self.broken = true;  // a broken promise: it takes the whole toward every one
  EXPECT_EQ(f.filter(self, u, nb, &mem).deferred, 0);
}

TEST(SafetyPromises, AStaleNeighbourIsJudgedByItsPromiseWhereThatIsTighterAndByItsReachOnceBroken) {
  // A neighbour heard 0.4 s ago at rest, 2.2 m away, this vehicle closing at 1 m/s: by its
  // reach (0.29 m and 1.43 m/s at the default 20-degree tilt) the barrier brakes. Its
  // promise (B = 0.1 m/s, A = 0.2 m/s^2) bounds it to 0.06 m and 0.2 m/s: room to spare.
  Pair pair(2.2, -1.0);
  const skein::SafetyFilter& f = pair.f;
  std::vector<skein::SafetyNeighbour>& nb = pair.nb;
  skein::SafetySelf& self = pair.self;
  nb[0].age_s = 0.4;
  const Vector3d u(0, -0.5, 0);
  skein::SafetyMemory mem;
  const skein::SafetyOutcome by_reach = f.filter(self, u, nb, &mem);
  ASSERT_EQ(by_reach.state, skein::SafetyState::Active);
  nb[0].promise = skein::Promise{0.1, 0.2};
  const skein::SafetyOutcome by_promise = f.filter(self, u, nb, &mem);
  EXPECT_EQ(by_promise.state, skein::SafetyState::Idle);
  EXPECT_EQ(by_promise.accel_mps2, u);
  // The barrier of (2) in closed form: r = B tau + A tau^2/2, sigma = B + A tau, tau the
  // sample's age and the lag, both at rest but this one: h = sqrt(2 A_pair (d - D - r)) + d' - sigma.
  const double tau = nb[0].age_s + pair.b.lag_s, r = 0.1 * tau + 0.1 * tau * tau, sigma = 0.1 + 0.2 * tau;
  const Vector3d pi = self.p_W + self.v_W * pair.b.lag_s;  // at rest in its acceleration
  const skein::PairBarrier pb = skein::pair_barrier(pi - nb[0].p_W, self.v_W, r, sigma, 2.0 * pair.b.brake_mps2(pair.sp),
                                                    0.5, Vector3d::Zero(), pair.sp, pair.b.brake_mps2(pair.sp));
  EXPECT_GT(pb.h, 0.0);
  EXPECT_LE(-pb.a.dot(u), pb.b + 1e-12) << "the command keeps the promise's half-space";
  // Beyond max_age_s its reach no longer holds; the promise does, up to intent_max_age_s:
  // judged inside the guarantee.
  nb[0].age_s = 1.0;
  EXPECT_FALSE(f.filter(self, u, nb, &mem).beyond);
  nb[0].promise = skein::Promise{};
  EXPECT_TRUE(f.filter(self, u, nb, &mem).beyond);
  // Having broken a promise of its own, it judges by reach alone (and takes the whole).
  nb[0].age_s = 0.4;
  nb[0].promise = skein::Promise{0.1, 0.2};
  self.broken = true;
  EXPECT_EQ(f.filter(self, u, nb, &mem).state, skein::SafetyState::Active);
}

TEST(MotionPromise, APromiseIsTheMeasuredDeviationAndTheReferencesAccelerationAndBindsItsPublisher) {
  skein::MotionPromiseParams p;  // window 2 s, commitment 2 s, margins 0.05 m/s and 0.2 m/s^2, 50 Hz
  skein::MotionPromise m(p);
  skein::Promise pr;
  Vector3d v(1.0, 0.0, 0.0);
  for (int k = 0; k < 50; ++k) {
    ASSERT_FALSE(m.check(v));
    pr = m.step(v, 0.03, 0.5, true);
  }
  EXPECT_DOUBLE_EQ(pr.dv_mps, 2.0 * (0.03 + p.rate_margin_mps));
  EXPECT_DOUBLE_EQ(pr.dv_rate_mps2, 0.5 + p.accel_margin_mps2);
  EXPECT_DOUBLE_EQ(pr.ball_m(1.0), pr.dv_mps + 0.5 * pr.dv_rate_mps2);
  // Accelerating as the reference does keeps every promise: |dv| <= B + A tau.
  for (int k = 0; k < 200; ++k) {
    v.x() += 0.5 * p.dt_s;
    ASSERT_FALSE(m.check(v)) << "step " << k;
    m.step(v, 0.03, 0.5, true);
  }
  // A jump beyond the last promise's (1): broken, nothing promised, until every promise
  // made before has expired (commit_s after the last).
  const Vector3d jump = v + Vector3d(0, pr.doubt_mps(p.dt_s) + 1e-3, 0);
  EXPECT_TRUE(m.check(jump));
  const int commit = static_cast<int>(std::lround(p.commit_s / p.dt_s));
  for (int k = 0; k < commit; ++k) {
    ASSERT_TRUE(m.broken()) << "step " << k;
    EXPECT_FALSE(m.step(jump, 0.0, 0.0, true).holds());
    m.check(jump);
  }
  EXPECT_FALSE(m.broken());
  EXPECT_TRUE(m.step(jump, 0.0, 0.0, true).holds()) << "flying its plan again, it promises again";
  // Off its plan it promises nothing, and so breaks nothing.
  skein::MotionPromise off(p);
  EXPECT_FALSE(off.step(v, 0.0, 0.0, false).holds());
  EXPECT_FALSE(off.check(v + Vector3d(5, 0, 0)));
}

TEST(PlanTube, TheTubeIsTheMeasuredMaximumWithItsMarginsAndBindsItsPublisher) {
  skein::PlanTubeParams p;  // window 2 s, commitment 2 s, margins 0.03 m and 0.05 m/s, 50 Hz
  skein::PlanTube tube(p);
  skein::Tube t;
  for (int k = 0; k < 50; ++k) t = tube.step(0.02, 0.01, true);
  EXPECT_DOUBLE_EQ(t.c_m, 0.02 + p.margin_m);
  EXPECT_DOUBLE_EQ(t.c_mps, 0.01 + p.rate_margin_mps);
  EXPECT_DOUBLE_EQ(t.at(1.0), 0.05 + 0.06);
  // An error that grows at the rate the tube allows stays inside every tube published.
  double e = 0.02;
  for (int k = 0; k < 100; ++k) {
    e += 0.04 * p.dt_s;  // 0.04 m/s: within 0.01 + 0.05
    t = tube.step(e, 0.04, true);
    ASSERT_TRUE(t.holds()) << "step " << k;
  }
  EXPECT_DOUBLE_EQ(t.c_m, e + p.margin_m);
  // A jump beyond (1) of the last tube: the promise is broken, no plan published.
  const skein::Tube before = tube.last();
  EXPECT_FALSE(tube.step(before.at(p.dt_s) + 1e-6, 0.0, true).holds());
  // Off its plan, nothing is published either; back on it and inside, a tube again.
  skein::PlanTube fresh(p);
  EXPECT_FALSE(fresh.step(0.01, 0.0, false).holds());
  EXPECT_TRUE(fresh.step(0.01, 0.0, true).holds());
  // The maximum forgets what is older than the window.
  for (int k = 0; k < 10; ++k) fresh.step(0.3, 0.0, false);
  for (int k = 0; k < 99; ++k) fresh.step(0.01, 0.0, true);
  EXPECT_GT(fresh.last().c_m, 0.3) << "still inside the window";
  fresh.step(0.01, 0.0, true);
  EXPECT_DOUBLE_EQ(fresh.last().c_m, 0.01 + p.margin_m) << "past it";
}

TEST(PlanTube, ABudgetLargerThanTheMeasuredTubeIsPublishedAsACeiling) {
  skein::PlanTubeParams p;
  skein::PlanTube tube(p);
  skein::Tube t = tube.step(0.02, 0.3, true, 0.1);
  EXPECT_DOUBLE_EQ(t.c_m, 0.1);
  EXPECT_DOUBLE_EQ(t.c_mps, 0.0) << "a ceiling does not grow with age";
  // A turn that raises the error fast, below the ceiling: the promise holds.
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(tube.step(0.02 + 0.007 * k, 0.35, true, 0.1).holds());
  // Beyond it: broken, whatever the rate.
  EXPECT_FALSE(tube.step(0.1001, 0.35, true, 0.1).holds());
  // A budget below what was measured: the measured tube, growing at its measured rate.
  skein::PlanTube tight(p);
  t = tight.step(0.08, 0.2, true, 0.05);
  EXPECT_DOUBLE_EQ(t.c_m, 0.08 + p.margin_m);
  EXPECT_DOUBLE_EQ(t.c_mps, 0.2 + p.rate_margin_mps);
}

TEST(PlanTube, TheWindowedMaximumIsTheBruteForceOne) {
  plant::Rng r(7);
  for (const std::size_t n : {1u, 2u, 7u, 100u}) {
    skein::WindowMax w(n);
    std::vector<double> all;
    for (int k = 0; k < 1000; ++k) {
      // Runs of equal, rising and falling values, as errors make them.
      const double v = k % 50 < 10 ? 0.5 : k % 50 < 30 ? r.uniform() : 1.0 - 0.01 * (k % 50);
      w.push(v);
      all.push_back(v);
      const auto from = all.end() - static_cast<std::ptrdiff_t>(std::min(n, all.size()));
      ASSERT_EQ(w.max(), *std::max_element(from, all.end())) << "window " << n << ", push " << k;
    }
  }
}
