// Hover linearization of the plant in quadrotor.hpp, and zero-order-hold discretization.
//
// Equilibrium: p = p0, v = 0, roll = pitch = 0, yaw = yaw0, w = 0, T = m g, tau = 0.
// Small-disturbance state x = [p(3) v(3) roll pitch yaw  w(3)], input u = [dT tau(3)]:
//
//   d/dt dp = dv
//   d/dt dv = g [s0 c0; -c0 s0; 0 0] [droll; dpitch] - (D/m) dv + e3 dT / m   (s0, c0: yaw0)
//   d/dt d(roll, pitch, yaw) = dw           (Euler rates equal body rates at hover)
//   d/dt dw = J^-1 dtau                     (w x Jw and the rotor gyro term vanish)
//
// which decouples (yaw0 = 0) into horizontal x: [x vx pitch q] <- tau_y,
// horizontal y: [y vy roll p] <- tau_x, vertical: [z vz] <- dT, directional: [yaw r] <- tau_z.
// Tests compare A and B with central finite differences of derivatives().
#pragma once

#include <Eigen/Core>

#include "skein/plant/quadrotor.hpp"

namespace skein::plant {

struct LinearModel {
  Eigen::MatrixXd A;
  Eigen::MatrixXd B;
};

/// The full 12-state hover model about yaw0.
LinearModel linearize_hover(const QuadrotorParams& params, double yaw0_rad = 0.0);

enum class Subsystem { HorizontalX, HorizontalY, Vertical, Directional };

/// One decoupled block of linearize_hover(params, 0).
LinearModel hover_subsystem(const QuadrotorParams& params, Subsystem which);

/// Exact zero-order-hold discretization: [Ad Bd; 0 I] = expm([A B; 0 0] dt).
LinearModel discretize_zoh(const LinearModel& continuous, double dt_s);

}  // namespace skein::plant
