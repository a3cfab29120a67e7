#include "skein/plant/quadrotor.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "skein/plant/rk4.hpp"

namespace skein::plant {
namespace {

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("plant.") + field + ": " + what);
}

Eigen::Vector4d saturate(const QuadrotorParams& params, const Eigen::Vector4d& cmd) {
  return cmd.cwiseMax(0.0).cwiseMin(params.rotor_speed_max_radps);
}

}  // namespace

void QuadrotorParams::validate() const {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  require(finite_pos(mass_kg), "mass_kg", "must be finite and > 0");
  require(finite_pos(gravity_mps2), "gravity_mps2", "must be finite and > 0");
  require(finite_pos(arm_length_m), "arm_length_m", "must be finite and > 0");
  require(finite_pos(thrust_coeff_Ns2), "thrust_coeff_Ns2", "must be finite and > 0");
  require(finite_pos(torque_coeff_Nms2), "torque_coeff_Nms2", "must be finite and > 0");
  require(std::isfinite(rotor_inertia_kgm2) && rotor_inertia_kgm2 >= 0, "rotor_inertia_kgm2",
          "must be finite and >= 0");
  require(inertia_kgm2.allFinite() && (inertia_kgm2.array() > 0).all(), "inertia_kgm2",
          "must be finite and > 0");
  require(linear_drag_kgps.allFinite() && (linear_drag_kgps.array() >= 0).all(),
          "linear_drag_kgps", "must be finite and >= 0");
  require(finite_pos(rotor_speed_max_radps), "rotor_speed_max_radps", "must be finite and > 0");
  require(std::isfinite(motor_time_constant_s) && motor_time_constant_s >= 0,
          "motor_time_constant_s", "must be finite and >= 0");
  require(max_thrust_N() > 1.2 * hover_thrust_N(), "rotor_speed_max_radps",
          "maximum thrust must exceed 1.2 times the weight");
}

double QuadrotorParams::hover_rotor_speed_radps() const {
  return std::sqrt(hover_thrust_N() / (4.0 * thrust_coeff_Ns2));
}

QuadrotorState::Vector QuadrotorState::pack() const {
  Vector x;
  x << p_W, v_W, q_WB.w(), q_WB.x(), q_WB.y(), q_WB.z(), w_B, rotor_speed_radps;
  return x;
}

QuadrotorState QuadrotorState::unpack(const Vector& x) {
  QuadrotorState s;
  s.p_W = x.segment<3>(0);
  s.v_W = x.segment<3>(3);
  s.q_WB = Eigen::Quaterniond(x(6), x(7), x(8), x(9));
  s.w_B = x.segment<3>(10);
  s.rotor_speed_radps = x.segment<4>(13);
  return s;
}

QuadrotorState QuadrotorState::hover(const QuadrotorParams& params, const Eigen::Vector3d& p_W,
                                     double yaw_rad) {
  QuadrotorState s;
  s.p_W = p_W;
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  s.rotor_speed_radps.setConstant(params.hover_rotor_speed_radps());
  return s;
}

Wrench rotor_wrench(const QuadrotorParams& params, const Eigen::Vector4d& omega) {
  const Eigen::Vector4d w2 = omega.cwiseProduct(omega);
  const double k = params.thrust_coeff_Ns2;
  const double l = params.arm_length_m;
  const double b = params.torque_coeff_Nms2;
  Wrench out;
  out.thrust_N = k * w2.sum();
  out.torque_B << l * k * (w2(1) - w2(3)), l * k * (w2(2) - w2(0)),
      b * (w2(0) - w2(1) + w2(2) - w2(3));
  return out;
}

Eigen::Vector4d allocate_rotor_speeds(const QuadrotorParams& params, const Wrench& wrench) {
  const double k = params.thrust_coeff_Ns2;
  const double lk = params.arm_length_m * k;
  const double b = params.torque_coeff_Nms2;
  const double T = wrench.thrust_N;
  const Eigen::Vector3d& tau = wrench.torque_B;
  // Closed-form inverse of the mixing above, per squared rotor speed.
  Eigen::Vector4d w2;
  w2(0) = T / (4 * k) - tau.y() / (2 * lk) + tau.z() / (4 * b);
  w2(1) = T / (4 * k) + tau.x() / (2 * lk) - tau.z() / (4 * b);
  w2(2) = T / (4 * k) + tau.y() / (2 * lk) + tau.z() / (4 * b);
  w2(3) = T / (4 * k) - tau.x() / (2 * lk) - tau.z() / (4 * b);
  const double max2 = params.rotor_speed_max_radps * params.rotor_speed_max_radps;
  return w2.cwiseMax(0.0).cwiseMin(max2).cwiseSqrt();
}

namespace {

// The rigid-body part of the state (p, v, q, w) and of its derivative, for a given rotor
// state (wrench and net rotor speed). Without motor lag the rotor speeds are constant over a
// step, so the integrator only carries these 13 numbers.
using Rigid = Eigen::Matrix<double, 13, 1>;
Rigid rigid_derivatives(const Rigid& x, const Wrench& wr, double omega_r, const QuadrotorParams& params,
                        const Environment& env) {
  const Eigen::Vector3d v = x.segment<3>(3);
  const Eigen::Quaterniond q(x(6), x(7), x(8), x(9));
  const Eigen::Vector3d w = x.segment<3>(10);
  const Eigen::Vector3d e3 = Eigen::Vector3d::UnitZ();
  // b3 = R(q) e3 for a quaternion that RK4's stages leave slightly off unit length.
  const double qw = q.w(), qx = q.x(), qy = q.y(), qz = q.z();
  const double inv_n2 = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz);
  const Eigen::Vector3d b3(2 * (qx * qz + qw * qy) * inv_n2, 2 * (qy * qz - qw * qx) * inv_n2,
                           (qw * qw - qx * qx - qy * qy + qz * qz) * inv_n2);
  const Eigen::Vector3d a =
      (wr.thrust_N * b3 - params.linear_drag_kgps.cwiseProduct(v - env.wind_W) + env.force_W) /
          params.mass_kg -
      params.gravity_mps2 * e3;

  const Eigen::Vector3d J = params.inertia_kgm2;
  Eigen::Vector3d tau = wr.torque_B - w.cross(J.cwiseProduct(w));
  if (params.rotor_gyroscopic) tau -= w.cross(params.rotor_inertia_kgm2 * omega_r * e3);
  // q_dot = 1/2 q (x) [0, w]
  const Eigen::Quaterniond wq(0.0, w.x(), w.y(), w.z());
  const Eigen::Quaterniond qd = q * wq;

  Rigid xd;
  xd.segment<3>(0) = v;
  xd.segment<3>(3) = a;
  xd.segment<4>(6) << 0.5 * qd.w(), 0.5 * qd.x(), 0.5 * qd.y(), 0.5 * qd.z();
  xd.segment<3>(10) = tau.cwiseQuotient(J);
  return xd;
}

double net_rotor_speed(const Eigen::Vector4d& omega) {
  return -omega(0) + omega(1) - omega(2) + omega(3);
}

}  // namespace

QuadrotorState::Vector derivatives(const QuadrotorState::Vector& x,
                                   const Eigen::Vector4d& rotor_cmd_radps,
                                   const QuadrotorParams& params, const Environment& env) {
  const Eigen::Vector4d cmd = saturate(params, rotor_cmd_radps);
  const bool lag = params.motor_time_constant_s > 0.0;
  const Eigen::Vector4d omega = lag ? Eigen::Vector4d(x.segment<4>(13)) : cmd;
  QuadrotorState::Vector xd;
  xd.head<13>() = rigid_derivatives(x.head<13>(), rotor_wrench(params, omega), net_rotor_speed(omega), params, env);
  xd.tail<4>() = lag ? Eigen::Vector4d((cmd - omega) / params.motor_time_constant_s) : Eigen::Vector4d::Zero();
  return xd;
}

QuadrotorState step(const QuadrotorState& s, const Eigen::Vector4d& rotor_cmd_radps,
                    const QuadrotorParams& params, const Environment& env, double dt_s) {
  QuadrotorState next;
  if (params.motor_time_constant_s > 0.0) {
    const auto f = [&](const QuadrotorState::Vector& x) {
      return derivatives(x, rotor_cmd_radps, params, env);
    };
    next = QuadrotorState::unpack(rk4_step(f, s.pack(), dt_s));
  } else {
    // Rotor speeds are constant over the step: the wrench is computed once.
    const Eigen::Vector4d omega = saturate(params, rotor_cmd_radps);
    const Wrench wr = rotor_wrench(params, omega);
    const double omega_r = net_rotor_speed(omega);
    const auto f = [&](const Rigid& x) { return rigid_derivatives(x, wr, omega_r, params, env); };
    QuadrotorState::Vector x = s.pack();
    x.head<13>() = rk4_step(f, Rigid(x.head<13>()), dt_s);
    next = QuadrotorState::unpack(x);
    next.rotor_speed_radps = omega;
  }
  next.q_WB.normalize();
  return next;
}

}  // namespace skein::plant
