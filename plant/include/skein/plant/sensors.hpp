// What a vehicle's sensors report of its true state (docs/estimation.md):
//   GNSS fix every n control steps (n = round(1 / (rate dt))), at steps k = 0 mod n:
//     p~ = p + n_p,  n_p ~ N(0, diag(s_h^2, s_h^2, s_v^2));  v~ = v + n_v,  n_v ~ N(0, s_vel^2 I)
//   attitude (AHRS), every step:  q~ = q (x) exp((b_att + n_att) / 2),  n_att ~ N(0, s_att^2 I)
//   gyro, every step:             w~ = w + b_gyro + n_w,                n_w ~ N(0, s_w^2 I)
//   b_att, b_gyro: constant per flight, drawn once from N(0, bias_sigma^2 I).
// One stream per vehicle, separate from its gusts. The inner attitude loop (1 kHz) is not
// modelled through these: it reads the true attitude, as a good AHRS would give it.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "skein/plant/quadrotor.hpp"
#include "skein/plant/random.hpp"

namespace skein::plant {

struct SensorParams {
  bool enabled = false;                 // false: the vehicle knows its true state
  double gnss_rate_hz = 10.0;
  double gnss_sigma_horizontal_m = 0.02;
  double gnss_sigma_vertical_m = 0.04;
  double gnss_sigma_velocity_mps = 0.05;
  double attitude_sigma_rad = 0.2 * M_PI / 180.0;
  double attitude_bias_sigma_rad = 0.0;
  double gyro_sigma_radps = 0.5 * M_PI / 180.0;
  double gyro_bias_sigma_radps = 0.0;

  void validate(double control_dt_s) const;  // throws std::invalid_argument naming the key
  /// Control steps between GNSS fixes.
  int gnss_every_steps(double control_dt_s) const;
};

struct Measurement {
  bool fix = false;  // p_W and v_W are a new GNSS fix
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
};

class Sensors {
 public:
  Sensors(const SensorParams& p, double control_dt_s, std::uint64_t seed);
  /// The reading at control step k of the true state.
  Measurement measure(std::int64_t k, const QuadrotorState& truth);
  const Eigen::Vector3d& attitude_bias_rad() const { return b_att_; }
  const Eigen::Vector3d& gyro_bias_radps() const { return b_gyro_; }

 private:
  Eigen::Vector3d normal3(double sx, double sy, double sz);
  SensorParams p_;
  int every_;
  Rng rng_;
  Eigen::Vector3d b_att_, b_gyro_;
};

}  // namespace skein::plant
