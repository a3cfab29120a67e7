// The vehicle's state estimator (docs/estimation.md): what the controllers use and what
// the vehicle publishes, in place of the true state.
//
// Per world axis a (x, y, z), a linear Kalman filter on s = [p v d]:
//   p' = v,  v' = u - c v + d,  d' = w_d       (c = D_a / m, the linear drag)
//   u = (T / m) b3_a - g [a = z]: the acceleration of the commanded collective thrust T along
//       the thrust direction b3, at the mean of the attitudes measured at k-1 and k;
//   d: every acceleration the model does not explain (wind drag D w / m, external forces,
//      thrust and attitude errors, attitude-sensor bias), a random walk of PSD q_d;
//   white model acceleration of PSD q_a + (g s_att)^2 dt (attitude noise through u).
// Discretized exactly at the control step (ZOH on u; Van Loan for Q). Measured at each
// GNSS fix: z = [p~ v~], R = diag(s_p^2, s_vel^2). Between fixes: prediction only.
// Attitude and body rates are the sensors' (noisy) readings.
//
// With the sensors off (scenario without `sensors`), the estimate is the true state and d
// comes from the velocity the model did not predict, low-passed with time constant tau_d:
//   d_raw(k) = (v_k - F_vv v_k-1 - B_v u) / F_vd,   d(k) = d(k-1) + (dt / tau_d)(d_raw - d(k-1)).
// The controllers subtract d from their acceleration (controller.hpp): integral action on
// every axis at any wind heading.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "skein/control/attitude.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/plant/quadrotor.hpp"
#include "skein/plant/sensors.hpp"

namespace skein {

/// What the vehicle believes of itself at step k.
struct Estimate {
  plant::QuadrotorState x;                                   // p, v estimated; q, w measured
  Eigen::Vector3d accel_disturbance_W = Eigen::Vector3d::Zero();  // d, m/s^2
  // What this step's fix changed in the belief, p^(k|k) - p^(k|k-1) and the same for v (0
  // between fixes and without sensors): the controllers move their memory of the previous
  // state by it, so a correction is a step in position, never a spike in velocity.
  Eigen::Vector3d correction_p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d correction_v_W = Eigen::Vector3d::Zero();
};

/// One axis's Kalman filter on [p v d]: s(k+1) = F s(k) + B u(k) + w, w ~ N(0, Q);
/// z = [p v] + n, n ~ N(0, R) at a fix.
struct AxisKalman {
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity(), Q = Eigen::Matrix3d::Zero();
  Eigen::Vector3d B = Eigen::Vector3d::Zero();
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
  void predict(double u, Eigen::Vector3d* s, Eigen::Matrix3d* P) const;
  void correct(const Eigen::Vector2d& z, Eigen::Vector3d* s, Eigen::Matrix3d* P) const;  // Joseph form
};

/// The estimator's memory: a value, like the controller's state.
struct EstimatorState {
  bool started = false;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();  // column a: [p v d] of axis a
  std::array<Eigen::Matrix3d, 3> P{};            // covariance per axis
  Eigen::Vector3d v_prev = Eigen::Vector3d::Zero();
  Eigen::Vector3d b3_prev = Eigen::Vector3d::UnitZ();
};

class StateEstimator {
 public:
  explicit StateEstimator(const Scenario& sc);

  /// One control step: from the measurement (sensors on) or the truth (sensors off) and the
  /// command flown since the last step.
  void update(const plant::Measurement* m, const plant::QuadrotorState& truth,
              const AttitudeCommand& last_cmd, EstimatorState* st, Estimate* out) const;

  bool filtering() const { return sensors_; }
  /// The filter of world axis 0, 1, 2 (x, y, z).
  const AxisKalman& axis(int a) const { return axes_[static_cast<size_t>(a)]; }

 private:
  Eigen::Vector3d thrust_accel(const Eigen::Vector3d& b3_mean, const AttitudeCommand& cmd) const;
  // What it takes from the scenario, by value.
  plant::QuadrotorParams vehicle_;
  double dt_s_;
  double disturbance_time_constant_s_;
  bool sensors_;
  std::array<AxisKalman, 3> axes_;
};

}  // namespace skein
