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
          "the maximum thrust (4 thrust_coeff_Ns2 rotor_speed_max_radps^2) must exceed 1.2 times "
          "the weight (mass_kg gravity_mps2)");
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

// The rigid-body part of the state (p, v, q, w; one zero pad so that Eigen vectorizes the
// RK4 combinations) and of its derivative. Without motor lag the rotor speeds are constant
// over a step, so the integrator only carries these numbers, and everything that depends on
// the rotors and the environment alone is computed once per step.
using Rigid = Eigen::Matrix<double, 14, 1>;

struct RigidInputs {
  double thrust_per_kg;        // T / m
  Eigen::Vector3d drag_per_kg; // diag(D) / m
  Eigen::Vector3d accel_bias;  // D v_wind / m + f_ext / m - g e3
  Eigen::Vector3d torque_B;    // tau of the rotors
  Eigen::Vector3d J, inv_J;
  double rotor_momentum;       // J_r Omega_r (0 without the gyroscopic term)

  RigidInputs(const Wrench& wr, double omega_r, const QuadrotorParams& params, const Environment& env)
      : thrust_per_kg(wr.thrust_N / params.mass_kg),
        drag_per_kg(params.linear_drag_kgps / params.mass_kg),
        accel_bias(drag_per_kg.cwiseProduct(env.wind_W) + env.force_W / params.mass_kg -
                   params.gravity_mps2 * Eigen::Vector3d::UnitZ()),
        torque_B(wr.torque_B),
        J(params.inertia_kgm2),
        inv_J(params.inertia_kgm2.cwiseInverse()),
        rotor_momentum(params.rotor_gyroscopic ? params.rotor_inertia_kgm2 * omega_r : 0.0) {}
};

Rigid rigid_derivatives(const Rigid& x, const RigidInputs& in) {
  const double vx = x(3), vy = x(4), vz = x(5);
  const double qw = x(6), qx = x(7), qy = x(8), qz = x(9);
  const double wx = x(10), wy = x(11), wz = x(12);
  // b3 = R(q) e3 for a quaternion that RK4's stages leave slightly off unit length.
  const double s = in.thrust_per_kg / (qw * qw + qx * qx + qy * qy + qz * qz);
  // J w_dot = tau - w x (J w) - w x (J_r Omega_r e3)
  const double hx = in.J.x() * wx, hy = in.J.y() * wy, hz = in.J.z() * wz + in.rotor_momentum;
  Rigid xd;
  xd(0) = vx;
  xd(1) = vy;
  xd(2) = vz;
  xd(3) = s * 2 * (qx * qz + qw * qy) - in.drag_per_kg.x() * vx + in.accel_bias.x();
  xd(4) = s * 2 * (qy * qz - qw * qx) - in.drag_per_kg.y() * vy + in.accel_bias.y();
  xd(5) = s * (qw * qw - qx * qx - qy * qy + qz * qz) - in.drag_per_kg.z() * vz + in.accel_bias.z();
  // q_dot = 1/2 q (x) [0, w]
  xd(6) = 0.5 * (-qx * wx - qy * wy - qz * wz);
  xd(7) = 0.5 * (qw * wx + qy * wz - qz * wy);
  xd(8) = 0.5 * (qw * wy + qz * wx - qx * wz);
  xd(9) = 0.5 * (qw * wz + qx * wy - qy * wx);
  xd(10) = (in.torque_B.x() - (wy * hz - wz * hy)) * in.inv_J.x();
  xd(11) = (in.torque_B.y() - (wz * hx - wx * hz)) * in.inv_J.y();
  xd(12) = (in.torque_B.z() - (wx * hy - wy * hx)) * in.inv_J.z();
  xd(13) = 0.0;
  return xd;
}

Rigid rigid_of(const QuadrotorState& s) {
  Rigid x;
  x << s.p_W, s.v_W, s.q_WB.w(), s.q_WB.x(), s.q_WB.y(), s.q_WB.z(), s.w_B, 0.0;
  return x;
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
  Rigid r;
  r << x.head<13>(), 0.0;
  QuadrotorState::Vector xd;
  xd.head<13>() =
      rigid_derivatives(r, RigidInputs(rotor_wrench(params, omega), net_rotor_speed(omega), params, env)).head<13>();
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
    const RigidInputs in(rotor_wrench(params, omega), net_rotor_speed(omega), params, env);
    const Rigid x = rk4_step([&](const Rigid& r) { return rigid_derivatives(r, in); }, rigid_of(s), dt_s);
    next.p_W = x.segment<3>(0);
    next.v_W = x.segment<3>(3);
    next.q_WB = Eigen::Quaterniond(x(6), x(7), x(8), x(9));
    next.w_B = x.segment<3>(10);
    next.rotor_speed_radps = omega;
  }
  next.q_WB.normalize();
  return next;
}

}  // namespace skein::plant
