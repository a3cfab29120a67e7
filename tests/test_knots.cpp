// A horizon carried as knots (control/knots.hpp) against oracles: a cubic in time comes back
// exactly (cubic Hermite interpolation is exact for cubics), a circle within the h^4 bound,
// knots are fixed points (through_knots twice is once), the wire carries the knots and
// expands them to what through_knots made (convert.hpp), and a bad knot count is refused.
#include <gtest/gtest.h>

#include <cmath>

#include "skein/control/knots.hpp"
#include "skein/dds/convert.hpp"

using namespace skein;

namespace {
constexpr double kDt = 0.02;
FormationRefMsg reference_of(double (*x)(double), double (*dx)(double), int samples) {
  FormationRefMsg r;
  r.follower_id = 1;
  r.dt_s = kDt;
  for (int j = 0; j < samples; ++j) {
    const double t = j * kDt;
    r.p_W.emplace_back(x(t), -2 * x(t), 10 + 0.5 * x(t));
    r.v_W.emplace_back(dx(t), -2 * dx(t), 0.5 * dx(t));
  }
  return r;
}
double cubic(double t) { return 1 - 2 * t + 3 * t * t - 0.7 * t * t * t; }
double cubic_rate(double t) { return -2 + 6 * t - 2.1 * t * t; }
}  // namespace

TEST(Knots, Count) {
  EXPECT_EQ(knot_count(101, 5), 21);
  EXPECT_EQ(knot_count(101, 1), 101);
  EXPECT_EQ(knot_count(101, 3), 0);  // 100 is no multiple of 3
  EXPECT_EQ(knot_count(1, 5), 1);
}

TEST(Knots, ACubicComesBackExactly) {
  const FormationRefMsg dense = reference_of(cubic, cubic_rate, 101);
  FormationRefMsg r = dense;
  through_knots(5, &r);
  ASSERT_EQ(r.p_W.size(), dense.p_W.size());
  for (std::size_t j = 0; j < r.p_W.size(); ++j) {
    EXPECT_LT((r.p_W[j] - dense.p_W[j]).norm(), 1e-12) << j;
    EXPECT_LT((r.v_W[j] - dense.v_W[j]).norm(), 1e-11) << j;
  }
}

TEST(Knots, ACircleWithinTheHermiteBound) {
  // p = R (cos wt, sin wt): |p''''| = R w^4; the cubic Hermite error is at most h^4 R w^4 / 384.
  const double R = 10, w = 0.5, h = 10 * kDt;
  FormationRefMsg r;
  r.dt_s = kDt;
  for (int j = 0; j <= 100; ++j) {
    const double t = j * kDt;
    r.p_W.emplace_back(R * std::cos(w * t), R * std::sin(w * t), 10);
    r.v_W.emplace_back(-R * w * std::sin(w * t), R * w * std::cos(w * t), 0);
  }
  const FormationRefMsg dense = r;
  through_knots(10, &r);
  double worst = 0;
  for (std::size_t j = 0; j < r.p_W.size(); ++j) worst = std::max(worst, (r.p_W[j] - dense.p_W[j]).norm());
  EXPECT_LE(worst, std::pow(h, 4) * R * std::pow(w, 4) / 384 * 1.0001);
  EXPECT_GT(worst, 0.0);  // between the knots it is an approximation
}

TEST(Knots, KnotsAreFixedPoints) {
  FormationRefMsg once = reference_of([](double t) { return std::sin(3 * t); }, [](double t) { return 3 * std::cos(3 * t); }, 101);
  through_knots(5, &once);
  FormationRefMsg twice = once;
  through_knots(5, &twice);
  for (std::size_t j = 0; j < once.p_W.size(); ++j) {
    EXPECT_EQ(once.p_W[j], twice.p_W[j]) << j;
    EXPECT_EQ(once.v_W[j], twice.v_W[j]) << j;
  }
}

TEST(Knots, TangentsStayUnit) {
  LeaderTrajectoryMsg m;
  m.dt_s = kDt;
  for (int j = 0; j <= 20; ++j) {
    const double a = 0.1 * j;  // a turn of 2 rad over the horizon
    m.p_W.emplace_back(j, 0, 10);
    m.v_W.emplace_back(1, 0, 0);
    m.tangent_W.emplace_back(std::cos(a), std::sin(a));
  }
  through_knots(5, &m);
  ASSERT_EQ(m.tangent_W.size(), 21u);
  for (const auto& t : m.tangent_W) EXPECT_NEAR(t.norm(), 1.0, 1e-12);
  EXPECT_NEAR(m.tangent_W[5].x(), std::cos(0.5), 1e-15);  // a knot
}

TEST(Knots, TheWireCarriesKnotsAndGivesBackWhatTheLeaderFlew) {
  FormationRefMsg r = reference_of([](double t) { return std::sin(t); }, [](double t) { return std::cos(t); }, 101);
  r.issue_step = 40;
  through_knots(5, &r);
  dds::WireReference w(512);
  dds::to_wire(r, {1, 2}, w.get(), 5);
  EXPECT_EQ(w.get()->p_W_m._length, 21u);
  EXPECT_DOUBLE_EQ(w.get()->dt_s, 5 * kDt);  // a generic reader sees samples every 0.1 s
  FormationRefMsg back;
  ASSERT_EQ(dds::from_wire(*w.get(), &back, {5, kDt}), "");
  EXPECT_DOUBLE_EQ(back.dt_s, kDt);
  ASSERT_EQ(back.p_W.size(), r.p_W.size());
  for (std::size_t j = 0; j < r.p_W.size(); ++j) {
    EXPECT_EQ(back.p_W[j], r.p_W[j]) << j;
    EXPECT_EQ(back.v_W[j], r.v_W[j]) << j;
  }
  // Another knot interval than the scenario's, or one knot only: refused, never flown.
  EXPECT_NE(dds::from_wire(*w.get(), &back, {4, kDt}), "");
  w.get()->p_W_m._length = w.get()->v_W_mps._length = 1;
  EXPECT_NE(dds::from_wire(*w.get(), &back, {5, kDt}), "");
}

TEST(Knots, TheTrajectoryOnTheWire) {
  LeaderTrajectoryMsg m;
  m.dt_s = kDt;
  for (int j = 0; j <= 100; ++j) {
    const double a = 0.01 * j;
    m.p_W.emplace_back(std::sin(a), a, 10);
    m.v_W.emplace_back(0.5 * std::cos(a), 0.5, 0);
    m.tangent_W.emplace_back(std::cos(a), std::sin(a));
  }
  m.slots = {{1, 2}, {2, 1}};
  through_knots(5, &m);
  dds::WireTrajectory w(512, 16);
  dds::to_wire(m, {1, 2}, w.get(), 5);
  EXPECT_EQ(w.get()->tangent_W._length, 21u);
  LeaderTrajectoryMsg back;
  ASSERT_EQ(dds::from_wire(*w.get(), &back, {5, kDt}), "");
  ASSERT_EQ(back.p_W.size(), 101u);
  for (std::size_t j = 0; j < 101; ++j) {
    EXPECT_EQ(back.p_W[j], m.p_W[j]) << j;
    EXPECT_EQ(back.tangent_W[j], m.tangent_W[j]) << j;
  }
  EXPECT_EQ(back.slots, m.slots);
}
