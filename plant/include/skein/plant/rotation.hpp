// Attitude helpers: ZYX Euler angles <-> unit quaternion q_WB.
//
//   R_WB = Rz(yaw) * Ry(pitch) * Rx(roll)        (W = ENU world, B = FLU body)
//
// Positive pitch tilts the nose down (thrust then points to +x_W at zero yaw), positive
// roll lifts the left side (thrust then points to -y_W at zero yaw). See docs/conventions.md.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace skein::plant {

struct Euler {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

inline Eigen::Quaterniond quaternion_from_euler(const Euler& e) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(e.yaw_rad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(e.pitch_rad, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(e.roll_rad, Eigen::Vector3d::UnitX()));
}

/// atan2(y, x), fast for the small angles that are common: six terms of the series of
/// atan(y / x) when |y| < 0.1 x (error below 0.1^13 / 13, 8e-15 relative), std::atan2
/// otherwise. The roll, read at every inner-loop step, and the tangent's turn per control
/// step are almost always that small; the series costs a fraction of atan2.
inline double atan2_small(double y, double x) {
  if (!(std::abs(y) < 0.1 * x)) return std::atan2(y, x);
  const double t = y / x, t2 = t * t;
  return t * (1.0 - t2 * (1.0 / 3 - t2 * (1.0 / 5 - t2 * (1.0 / 7 - t2 * (1.0 / 9 - t2 / 11)))));
}

inline Euler euler_from_quaternion(const Eigen::Quaterniond& q_WB) {
  const Eigen::Matrix3d R = q_WB.toRotationMatrix();
  Euler e;
  e.pitch_rad = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  e.roll_rad = atan2_small(R(2, 1), R(2, 2));
  e.yaw_rad = std::atan2(R(1, 0), R(0, 0));
  return e;
}

/// Wraps an angle to [-pi, pi).
inline double wrap_angle(double a_rad) {
  if (a_rad >= -M_PI && a_rad < M_PI) return a_rad;  // the common case, without fmod
  const double two_pi = 2.0 * M_PI;
  a_rad = std::fmod(a_rad + M_PI, two_pi);
  if (a_rad < 0) a_rad += two_pi;
  return a_rad - M_PI;
}

}  // namespace skein::plant
