// The pitch/roll/yaw module (inner loop) and the collective-thrust vertical mapping.
//
// Inner loop (per body axis, PD on ZYX Euler angles, body rates as angle rates):
//   tau = J (kp (angle_cmd - angle) - kd w) + w x (J w)
// Vertical mapping:
//   T = m (g + a_z_cmd) / (cos roll cos pitch),  clamped to [thrust_min, thrust_max]
// World tilt: the horizontal controllers command tau_W = (b3_x / b3_z, b3_y / b3_z), the
// thrust direction b3 = R_WB e3 expressed as tangents, so that a_xy = (g + a_z) tau_W.
// tilt_to_attitude() inverts R_WB e3 = Rz(yaw) (sin p cos r, -sin r, cos p cos r) exactly.
//
// The closed inner loop seen by the horizontal MPC, per world axis (small angles):
//   p' = v,  v' = g tau - (D/m) v,  tau'' = kp (tau_cmd - tau) - kd tau'
// is built in inner_loop_model() by closing this PD around hover_subsystem(), not typed in.
#pragma once

#include <Eigen/Core>

#include "skein/plant/linearization.hpp"
#include "skein/plant/quadrotor.hpp"
#include "skein/plant/rotation.hpp"

namespace skein {

struct AttitudeParams {
  double tilt_kp_per_s2 = 400.0;  // roll/pitch: natural frequency 20 rad/s
  double tilt_kd_per_s = 36.0;    // damping ratio 0.9
  double yaw_kp_per_s2 = 16.0;
  double yaw_kd_per_s = 8.0;
  double tilt_limit_rad = 20.0 * M_PI / 180.0;
  void validate() const;  // throws std::invalid_argument
};

/// What the outer loops hand to the inner loop for one control period.
struct AttitudeCommand {
  plant::Euler attitude;       // roll and pitch commands, yaw to hold
  double accel_z_mps2 = 0.0;   // vertical acceleration command from the LQT
};

/// Inner-loop rotor speed commands for the current (measured) state.
Eigen::Vector4d attitude_control(const plant::QuadrotorState& s, const AttitudeCommand& cmd,
                                 const AttitudeParams& ap, const plant::QuadrotorParams& vp);

/// Collective thrust that gives vertical acceleration a_z at the current attitude.
double collective_thrust(const plant::QuadrotorState& s, double accel_z_mps2,
                         const plant::QuadrotorParams& vp);
/// The same for a thrust direction with vertical component b3_z (floored at 0.5).
double collective_thrust(double b3_z, double accel_z_mps2, const plant::QuadrotorParams& vp);

/// World tilt tangents tau_W and their rates from the measured attitude and body rates.
struct WorldTilt {
  Eigen::Vector2d tilt = Eigen::Vector2d::Zero();
  Eigen::Vector2d rate_per_s = Eigen::Vector2d::Zero();
};
WorldTilt world_tilt(const plant::QuadrotorState& s);
/// The tangents alone, of an attitude (b3 = R_WB e3: (b3_x / b3_z, b3_y / b3_z)).
Eigen::Vector2d world_tilt(const Eigen::Quaterniond& q_WB);
/// The same at roll, pitch, yaw (a state message's euler_rad: VehicleStateMsg::thrust_tilt).
Eigen::Vector2d thrust_tilt(const Eigen::Vector3d& euler_rad);

/// Roll and pitch that point the thrust along (tau_x, tau_y, 1) at the given yaw.
plant::Euler tilt_to_attitude(const Eigen::Vector2d& tilt, double yaw_rad);

/// Limits the tilt vector's magnitude to tan(tilt_limit).
Eigen::Vector2d limit_tilt(const Eigen::Vector2d& tilt, double tilt_limit_rad);

/// Continuous model of one horizontal world axis with the inner loop closed:
/// state [p v tau tau'], input tau_cmd.
plant::LinearModel inner_loop_model(const plant::QuadrotorParams& vp, const AttitudeParams& ap);

/// Continuous vertical model [z vz] with input a_z_cmd (thrust mapping closed).
plant::LinearModel vertical_model(const plant::QuadrotorParams& vp);

}  // namespace skein
