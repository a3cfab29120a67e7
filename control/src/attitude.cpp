#include "skein/control/attitude.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace skein {

void AttitudeParams::validate() const {
  auto pos = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0)
      throw std::invalid_argument(std::string("controller.") + name +
                                  ": must be finite and > 0");
  };
  pos(tilt_kp_per_s2, "tilt_kp_per_s2");
  pos(tilt_kd_per_s, "tilt_kd_per_s");
  pos(yaw_kp_per_s2, "yaw_kp_per_s2");
  pos(yaw_kd_per_s, "yaw_kd_per_s");
  if (!std::isfinite(tilt_limit_rad) || tilt_limit_rad <= 0 || tilt_limit_rad >= M_PI / 3)
    throw std::invalid_argument("controller.tilt_limit_deg: must be in (0, 60)");
}

double collective_thrust(const plant::QuadrotorState& s, double accel_z_mps2,
                         const plant::QuadrotorParams& vp) {
  return collective_thrust(s.q_WB.toRotationMatrix()(2, 2), accel_z_mps2, vp);
}

double collective_thrust(double b3_z, double accel_z_mps2, const plant::QuadrotorParams& vp) {
  const double T = vp.mass_kg * (vp.gravity_mps2 + accel_z_mps2) / std::max(b3_z, 0.5);
  return std::clamp(T, 0.1 * vp.hover_thrust_N(), 0.95 * vp.max_thrust_N());
}

Eigen::Vector4d attitude_control(const plant::QuadrotorState& s, const AttitudeCommand& cmd,
                                 const AttitudeParams& ap, const plant::QuadrotorParams& vp) {
  const plant::Euler e = plant::euler_from_quaternion(s.q_WB);
  const Eigen::Vector3d err(cmd.attitude.roll_rad - e.roll_rad,
                            cmd.attitude.pitch_rad - e.pitch_rad,
                            plant::wrap_angle(cmd.attitude.yaw_rad - e.yaw_rad));
  const Eigen::Vector3d kp(ap.tilt_kp_per_s2, ap.tilt_kp_per_s2, ap.yaw_kp_per_s2);
  const Eigen::Vector3d kd(ap.tilt_kd_per_s, ap.tilt_kd_per_s, ap.yaw_kd_per_s);
  const Eigen::Vector3d& J = vp.inertia_kgm2;
  const Eigen::Vector3d alpha = kp.cwiseProduct(err) - kd.cwiseProduct(s.w_B);
  plant::Wrench w;
  w.torque_B = J.cwiseProduct(alpha) + s.w_B.cross(J.cwiseProduct(s.w_B));
  w.thrust_N = collective_thrust(s, cmd.accel_z_mps2, vp);
  return plant::allocate_rotor_speeds(vp, w);
}

Eigen::Vector2d world_tilt(const Eigen::Quaterniond& q_WB) {
  const Eigen::Vector3d b3 = q_WB.toRotationMatrix().col(2);
  return Eigen::Vector2d(b3.x() / b3.z(), b3.y() / b3.z());
}

WorldTilt world_tilt(const plant::QuadrotorState& s) {
  const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
  const Eigen::Vector3d b3 = R.col(2);
  // d/dt (R e3) = R (w x e3) = R (w_y, -w_x, 0)
  const Eigen::Vector3d b3_dot = R * Eigen::Vector3d(s.w_B.y(), -s.w_B.x(), 0.0);
  WorldTilt t;
  t.tilt << b3.x() / b3.z(), b3.y() / b3.z();
  for (int i = 0; i < 2; ++i)
    t.rate_per_s(i) = (b3_dot(i) * b3.z() - b3(i) * b3_dot.z()) / (b3.z() * b3.z());
  return t;
}

Eigen::Vector2d thrust_tilt(const Eigen::Vector3d& euler_rad) {
  return world_tilt(plant::quaternion_from_euler(plant::Euler{euler_rad(0), euler_rad(1), euler_rad(2)}));
}

plant::Euler tilt_to_attitude(const Eigen::Vector2d& tilt, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  // Thrust direction in the yaw-aligned frame.
  const Eigen::Vector3d d =
      Eigen::Vector3d(c * tilt.x() + s * tilt.y(), -s * tilt.x() + c * tilt.y(), 1.0).normalized();
  plant::Euler e;
  e.roll_rad = std::asin(std::clamp(-d.y(), -1.0, 1.0));
  e.pitch_rad = std::atan2(d.x(), d.z());
  e.yaw_rad = yaw_rad;
  return e;
}

Eigen::Vector2d limit_tilt(const Eigen::Vector2d& tilt, double tilt_limit_rad) {
  const double max = std::tan(tilt_limit_rad);
  const double n = tilt.norm();
  return n > max ? Eigen::Vector2d(tilt * (max / n)) : tilt;
}

plant::LinearModel inner_loop_model(const plant::QuadrotorParams& vp, const AttitudeParams& ap) {
  // x axis of the hover model: [x vx pitch q] <- tau_y, with tau_y = Iyy (kp (u - pitch) - kd q).
  plant::LinearModel m = plant::hover_subsystem(vp, plant::Subsystem::HorizontalX);
  const double Iyy = vp.inertia_kgm2.y();
  Eigen::RowVector4d K(0.0, 0.0, Iyy * ap.tilt_kp_per_s2, Iyy * ap.tilt_kd_per_s);
  m.A -= m.B * K;
  m.B *= Iyy * ap.tilt_kp_per_s2;
  return m;
}

plant::LinearModel vertical_model(const plant::QuadrotorParams& vp) {
  plant::LinearModel m = plant::hover_subsystem(vp, plant::Subsystem::Vertical);
  m.B *= vp.mass_kg;  // dT = m a_z
  return m;
}

}  // namespace skein
