// The state estimator: its Kalman filter is consistent with its own model (normalized
// estimation error squared within chi-squared bounds over seeded Monte Carlo runs of the
// very model it assumes), the discretization matches closed forms, and in a flight its
// belief is what the vehicle publishes while the monitor judges the truth.
#include <cmath>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "skein/vehicle/estimator.hpp"
#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"
#include "skein/plant/random.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {

skein::Scenario hover_scenario(bool sensors) {
  skein::Scenario sc = config::parse_scenario(R"(
name: hover
duration_s: 30
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
path: {waypoints_m: [[0, 0], [100, 0]], start_s: 1000}
)", "hover.yaml");
  sc.sensors.enabled = sensors;
  return sc;
}

Eigen::Vector3d normal3(plant::Rng* r) { return Eigen::Vector3d(r->normal(), r->normal(), r->normal()); }

}  // namespace

TEST(Estimator, DiscreteModelMatchesTheClosedFormWithoutDrag) {
  skein::Scenario sc = hover_scenario(true);
  sc.vehicle.linear_drag_kgps.setZero();
  const skein::StateEstimator est(sc);
  const double T = sc.control_dt_s;
  const skein::AxisKalman& f = est.axis(0);
  // Triple integrator: F = [[1 T T^2/2] [0 1 T] [0 0 1]], B = [T^2/2 T 0].
  Eigen::Matrix3d F;
  F << 1, T, T * T / 2, 0, 1, T, 0, 0, 1;
  EXPECT_LT((f.F - F).norm(), 1e-12);
  EXPECT_LT((f.B - Eigen::Vector3d(T * T / 2, T, 0)).norm(), 1e-12);
  // Q for white noise qa on v' and qd on d': the known integrals.
  const double qa = std::pow(sc.estimator.accel_noise_mps2, 2) + std::pow(sc.vehicle.gravity_mps2 * sc.sensors.attitude_sigma_rad, 2) * T;
  const double qd = std::pow(sc.estimator.disturbance_rate_mps3, 2);
  Eigen::Matrix3d Q;
  Q << qa * T * T * T / 3 + qd * std::pow(T, 5) / 20, qa * T * T / 2 + qd * std::pow(T, 4) / 8, qd * T * T * T / 6,
      qa * T * T / 2 + qd * std::pow(T, 4) / 8, qa * T + qd * T * T * T / 3, qd * T * T / 2,
      qd * T * T * T / 6, qd * T * T / 2, qd * T;
  EXPECT_LT((f.Q - Q).norm(), 1e-9 * Q.norm());
}

TEST(Estimator, KalmanFilterIsConsistentWithItsModel) {
  // Monte Carlo on the filter's own model: truth s(k+1) = F s + B u + w, fixes every n steps.
  // The average NEES over M runs at a step is chi^2(3 M) / M when the filter is consistent.
  const skein::Scenario sc = hover_scenario(true);
  const skein::StateEstimator est(sc);
  const int every = sc.sensors.gnss_every_steps(sc.control_dt_s);
  ASSERT_EQ(every, 5);
  const int M = 300, K = 400;
  const std::vector<int> checks{49, 50, 150, 152, 299, 399};
  for (int a = 0; a < 3; ++a) {
    const skein::AxisKalman& f = est.axis(a);
    const Eigen::Matrix3d Lq = f.Q.llt().matrixL();
    const Eigen::Matrix2d Lr = f.R.llt().matrixL();
    std::vector<double> nees(K, 0.0);
    for (int m = 0; m < M; ++m) {
      plant::Rng rng(1000 + 17 * m + a);
      Eigen::Matrix3d P = Eigen::Vector3d(f.R(0, 0), f.R(1, 1), 1.0).asDiagonal();
      Eigen::Vector3d x(0.0, 0.0, rng.normal());  // d drawn from the initial belief N(0, 1)
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      s.head<2>() = x.head<2>() + Lr * Eigen::Vector2d(rng.normal(), rng.normal());
      for (int k = 1; k < K; ++k) {
        const double u = std::sin(0.01 * k);
        x = f.F * x + f.B * u + Lq * normal3(&rng);
        f.predict(u, &s, &P);
        if (k % every == 0) f.correct(x.head<2>() + Lr * Eigen::Vector2d(rng.normal(), rng.normal()), &s, &P);
        const Eigen::Vector3d e = x - s;
        nees[static_cast<size_t>(k)] += e.dot(P.ldlt().solve(e)) / M;
      }
    }
    // chi^2(900) / 300: mean 3, sd sqrt(2 * 900) / 300 = 0.141; bounds at 99.9 % two-sided.
    for (int k : checks) {
      EXPECT_GT(nees[static_cast<size_t>(k)], 3.0 - 3.29 * 0.1414) << "axis " << a << " step " << k;
      EXPECT_LT(nees[static_cast<size_t>(k)], 3.0 + 3.29 * 0.1414) << "axis " << a << " step " << k;
    }
  }
}

TEST(Estimator, WithoutSensorsTheBeliefIsTheTruthAndTheFlightIsUnchanged) {
  const skein::Scenario sc = hover_scenario(false);
  skein::Vehicle v(sc, 0);
  for (std::int64_t k = 0; k < 200; ++k) {
    v.control(k, skein::Inbox{});
    ASSERT_EQ(v.estimate().x.p_W, v.truth().p_W);
    ASSERT_EQ(v.estimate().x.v_W, v.truth().v_W);
    ASSERT_EQ(v.last_state().p_W, v.last_state().truth_p_W);
    v.advance();
  }
}

TEST(Estimator, DisturbanceEstimateFindsASteadyForce) {
  // A constant 0.2 N push along +y on a 0.468 kg vehicle: d_y -> 0.427 m/s^2, with and
  // without sensors; the position held within centimetres (integral action).
  for (bool sensors : {false, true}) {
    skein::Scenario sc = hover_scenario(sensors);
    sc.force_events.push_back({0.0, 1000.0, 0, Eigen::Vector3d(0.0, 0.2, 0.0)});
    skein::Vehicle v(sc, 0);
    double d_mean = 0.0, y_max = 0.0;
    const int from = 500, to = 1500;  // after 10 s, over 20 s
    for (std::int64_t k = 0; k <= to; ++k) {
      v.control(k, skein::Inbox{});
      if (k > from) {
        d_mean += v.estimate().accel_disturbance_W.y() / (to - from);
        y_max = std::max(y_max, std::abs(v.truth().p_W.y()));
      }
      v.advance();
    }
    EXPECT_NEAR(d_mean, 0.2 / sc.vehicle.mass_kg, sensors ? 0.02 : 0.002) << sensors;
    EXPECT_LT(y_max, sensors ? 0.06 : 0.002) << sensors;
  }
}

TEST(Estimator, NoisyFlightPublishesItsBeliefAndTheMonitorJudgesTheTruth) {
  skein::Scenario sc = hover_scenario(true);
  sc.duration_s = 20;
  const monitor::Summary s = sim::run(sc, nullptr);
  ASSERT_EQ(s.estimation.size(), 1u);
  const double sh = sc.sensors.gnss_sigma_horizontal_m, sv = sc.sensors.gnss_sigma_vertical_m;
  // The filter averages fixes: its error is below one fix's and not zero.
  EXPECT_GT(s.estimation[0].rms_m, 0.1 * sh);
  EXPECT_LT(s.estimation[0].rms_m, std::sqrt(2 * sh * sh + sv * sv));
  EXPECT_LT(s.max_altitude_error_m, 0.1);
}
