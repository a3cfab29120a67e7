#include "skein/plant/linearization.hpp"

#include <cmath>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

namespace skein::plant {

LinearModel linearize_hover(const QuadrotorParams& p, double yaw0_rad) {
  LinearModel m{Eigen::MatrixXd::Zero(12, 12), Eigen::MatrixXd::Zero(12, 4)};
  const double s0 = std::sin(yaw0_rad), c0 = std::cos(yaw0_rad), g = p.gravity_mps2;
  m.A.block<3, 3>(0, 3).setIdentity();
  m.A.block<3, 3>(3, 3) = (-p.linear_drag_kgps / p.mass_kg).asDiagonal();
  // d(R e3)/d(roll) and d(R e3)/d(pitch) at roll = pitch = 0, scaled by T/m = g.
  m.A(3, 6) = g * s0;
  m.A(4, 6) = -g * c0;
  m.A(3, 7) = g * c0;
  m.A(4, 7) = g * s0;
  m.A.block<3, 3>(6, 9).setIdentity();
  m.B(5, 0) = 1.0 / p.mass_kg;
  m.B.block<3, 3>(9, 1) = p.inertia_kgm2.cwiseInverse().asDiagonal();
  return m;
}

LinearModel hover_subsystem(const QuadrotorParams& params, Subsystem which) {
  const LinearModel full = linearize_hover(params, 0.0);
  auto pick = [&](std::initializer_list<int> states, int input) {
    const int n = static_cast<int>(states.size());
    LinearModel m{Eigen::MatrixXd(n, n), Eigen::MatrixXd(n, 1)};
    int i = 0;
    for (int si : states) {
      int j = 0;
      for (int sj : states) m.A(i, j++) = full.A(si, sj);
      m.B(i, 0) = full.B(si, input);
      ++i;
    }
    return m;
  };
  switch (which) {
    case Subsystem::HorizontalX: return pick({0, 3, 7, 10}, 2);
    case Subsystem::HorizontalY: return pick({1, 4, 6, 9}, 1);
    case Subsystem::Vertical: return pick({2, 5}, 0);
    case Subsystem::Directional: return pick({8, 11}, 3);
  }
  throw std::invalid_argument("hover_subsystem: unknown subsystem");
}

LinearModel discretize_zoh(const LinearModel& c, double dt_s) {
  const Eigen::Index n = c.A.rows(), m = c.B.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = c.A * dt_s;
  M.topRightCorner(n, m) = c.B * dt_s;
  const Eigen::MatrixXd E = M.exp();
  return LinearModel{E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

}  // namespace skein::plant
