// Nonlinear 6-DOF quadrotor ("+" layout), after control.md and Luukkonen (2011).
//
//   p_dot = v                                             (world frame W, ENU, m)
//   m v_dot = R_WB [0 0 T]^T - m g e3 - D (v - v_wind) + f_ext
//   q_dot = 1/2 q (x) [0, w_B]                            (unit quaternion q_WB)
//   J w_dot = tau - w x (J w) - w x (J_r Omega_r e3)      (body frame B, FLU, rad/s)
//   T = k sum Omega_i^2
//   tau_x = l k (Omega_2^2 - Omega_4^2)                   (left minus right)
//   tau_y = l k (Omega_3^2 - Omega_1^2)                   (back minus front)
//   tau_z = b (Omega_1^2 - Omega_2^2 + Omega_3^2 - Omega_4^2)
//   Omega_r = -Omega_1 + Omega_2 - Omega_3 + Omega_4      (net rotor speed along +z_B)
//
// Motors: 1 front (+x_B), 2 left (+y_B), 3 back (-x_B), 4 right (-y_B). Motors 1 and 3 spin
// clockwise seen from above, 2 and 4 counter-clockwise; a clockwise rotor's reaction torque
// yaws the body counter-clockwise (+z). Rotor speeds saturate at [0, Omega_max]; an optional
// first-order motor lag (time constant tau_m, 0 = none) filters the saturated command.
//
// Departure from control.md: none in the equations; the gyroscopic term is on by default.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace skein::plant {

/// Constant description of one vehicle. Defaults: Luukkonen (2011).
struct QuadrotorParams {
  double mass_kg = 0.468;
  double gravity_mps2 = 9.81;
  double arm_length_m = 0.225;
  double thrust_coeff_Ns2 = 2.980e-6;       // k: thrust per rotor = k Omega^2
  double torque_coeff_Nms2 = 1.140e-7;      // b: drag torque per rotor = b Omega^2
  double rotor_inertia_kgm2 = 3.357e-5;     // J_r
  Eigen::Vector3d inertia_kgm2{4.856e-3, 4.856e-3, 8.801e-3};  // diag(Ixx, Iyy, Izz)
  Eigen::Vector3d linear_drag_kgps{0.25, 0.25, 0.25};          // diag(D)
  double rotor_speed_max_radps = 1000.0;
  double motor_time_constant_s = 0.0;       // 0: no motor lag
  bool rotor_gyroscopic = true;

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
  /// Rotor speed at which the four rotors together carry the weight.
  double hover_rotor_speed_radps() const;
  double hover_thrust_N() const { return mass_kg * gravity_mps2; }
  double max_thrust_N() const {
    return 4.0 * thrust_coeff_Ns2 * rotor_speed_max_radps * rotor_speed_max_radps;
  }
};

/// The changing numbers of one vehicle.
struct QuadrotorState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();   // position, m
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();   // velocity, m/s
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();   // body rates, rad/s
  Eigen::Vector4d rotor_speed_radps = Eigen::Vector4d::Zero();  // used with motor lag

  static constexpr int kSize = 17;
  using Vector = Eigen::Matrix<double, kSize, 1>;
  Vector pack() const;
  static QuadrotorState unpack(const Vector& x);

  /// Hovering at rest at p with the given yaw, rotors at hover speed.
  static QuadrotorState hover(const QuadrotorParams& params, const Eigen::Vector3d& p_W,
                              double yaw_rad = 0.0);
};

/// External influences on the rigid body over one step.
struct Environment {
  Eigen::Vector3d wind_W = Eigen::Vector3d::Zero();   // air velocity, m/s
  Eigen::Vector3d force_W = Eigen::Vector3d::Zero();  // external force, N
};

/// Collective thrust (N) and body torques (N m) produced by four rotor speeds.
struct Wrench {
  double thrust_N = 0.0;
  Eigen::Vector3d torque_B = Eigen::Vector3d::Zero();
};

Wrench rotor_wrench(const QuadrotorParams& params, const Eigen::Vector4d& rotor_speed_radps);

/// Inverse of rotor_wrench: rotor speeds that produce (T, tau), each rotor saturated.
Eigen::Vector4d allocate_rotor_speeds(const QuadrotorParams& params, const Wrench& wrench);

/// Time derivative of the packed state for rotor speed commands (saturated here).
QuadrotorState::Vector derivatives(const QuadrotorState::Vector& x,
                                   const Eigen::Vector4d& rotor_cmd_radps,
                                   const QuadrotorParams& params, const Environment& env);

/// One RK4 step of dt_s, quaternion renormalized; rotor speeds jump to the saturated
/// command when there is no motor lag.
QuadrotorState step(const QuadrotorState& s, const Eigen::Vector4d& rotor_cmd_radps,
                    const QuadrotorParams& params, const Environment& env, double dt_s);

}  // namespace skein::plant
