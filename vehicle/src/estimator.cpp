#include "skein/vehicle/estimator.hpp"

#include <cmath>

#include <unsupported/Eigen/MatrixFunctions>

namespace skein {
namespace {

Eigen::Vector3d thrust_axis(const Eigen::Quaterniond& q) { return q.toRotationMatrix().col(2); }

}  // namespace

void AxisKalman::predict(double u, Eigen::Vector3d* s, Eigen::Matrix3d* P) const {
  *s = F * *s + B * u;
  *P = F * *P * F.transpose() + Q;
}

void AxisKalman::correct(const Eigen::Vector2d& z, Eigen::Vector3d* s, Eigen::Matrix3d* P) const {
  const Eigen::Matrix2d S = P->topLeftCorner<2, 2>() + R;
  const Eigen::Matrix<double, 3, 2> K = P->leftCols<2>() * S.inverse();
  *s += K * (z - s->head<2>());
  Eigen::Matrix3d IKH = Eigen::Matrix3d::Identity();
  IKH.leftCols<2>() -= K;
  *P = IKH * *P * IKH.transpose() + K * R * K.transpose();
}

StateEstimator::StateEstimator(const Scenario& sc)
    : vehicle_(sc.vehicle),
      dt_s_(sc.control_dt_s),
      disturbance_time_constant_s_(sc.estimator.disturbance_time_constant_s),
      sensors_(sc.sensors.enabled) {
  const double dt = sc.control_dt_s;
  const plant::SensorParams& sp = sc.sensors;
  const EstimatorParams& ep = sc.estimator;
  const double g = sc.vehicle.gravity_mps2;
  for (int a = 0; a < 3; ++a) {
    const double c = sc.vehicle.linear_drag_kgps(a) / sc.vehicle.mass_kg;
    Eigen::Matrix3d A;
    A << 0, 1, 0, 0, -c, 1, 0, 0, 0;
    const Eigen::Vector3d Bc(0, 1, 0);
    // ZOH on u: exp([[A, B], [0, 0]] dt).
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    M.topLeftCorner<3, 3>() = A * dt;
    M.topRightCorner<3, 1>() = Bc * dt;
    const Eigen::Matrix4d E = M.exp();
    AxisKalman& f = axes_[static_cast<size_t>(a)];
    f.F = E.topLeftCorner<3, 3>();
    f.B = E.topRightCorner<3, 1>();
    // Van Loan for the process noise: white acceleration on v, random walk on d.
    const double att = sensors_ ? g * sp.attitude_sigma_rad : 0.0;
    const double qa = ep.accel_noise_mps2 * ep.accel_noise_mps2 + (a < 2 ? att * att * dt : 0.0);
    const Eigen::Matrix3d Qc = Eigen::Vector3d(0.0, qa, ep.disturbance_rate_mps3 * ep.disturbance_rate_mps3).asDiagonal();
    Eigen::Matrix<double, 6, 6> V = Eigen::Matrix<double, 6, 6>::Zero();
    V.topLeftCorner<3, 3>() = -A * dt;
    V.topRightCorner<3, 3>() = Qc * dt;
    V.bottomRightCorner<3, 3>() = A.transpose() * dt;
    const Eigen::Matrix<double, 6, 6> EV = V.exp();
    f.Q = f.F * EV.topRightCorner<3, 3>();
    f.Q = 0.5 * (f.Q + f.Q.transpose());
    const double sp_a = a < 2 ? sp.gnss_sigma_horizontal_m : sp.gnss_sigma_vertical_m;
    f.R = Eigen::Vector2d(sp_a * sp_a, sp.gnss_sigma_velocity_mps * sp.gnss_sigma_velocity_mps).asDiagonal();
  }
}

Eigen::Vector3d StateEstimator::thrust_accel(const Eigen::Vector3d& b3,
                                             const AttitudeCommand& cmd) const {
  // The inner loop recomputes T from the attitude at the plant rate (attitude.hpp).
  const double f = collective_thrust(b3.z(), cmd.accel_z_mps2, vehicle_) / vehicle_.mass_kg;
  return f * b3 - vehicle_.gravity_mps2 * Eigen::Vector3d::UnitZ();
}

void StateEstimator::update(const plant::Measurement* m, const plant::QuadrotorState& truth,
                            const AttitudeCommand& last_cmd, EstimatorState* st, Estimate* out) const {
  plant::QuadrotorState& x = out->x;
  x = truth;  // rotor speeds and, without sensors, everything
  if (sensors_) {
    x.q_WB = m->q_WB;
    x.w_B = m->w_B;
  }
  const Eigen::Vector3d b3 = thrust_axis(x.q_WB);
  const double dt = dt_s_;
  if (!st->started) {
    st->started = true;
    st->s.setZero();
    if (sensors_) {
      // The first step is a fix (k = 0 mod n): start from it.
      st->s.row(0) = m->p_W.transpose();
      st->s.row(1) = m->v_W.transpose();
      for (int a = 0; a < 3; ++a) {
        st->P[static_cast<size_t>(a)].setZero();
        st->P[static_cast<size_t>(a)].topLeftCorner<2, 2>() = axes_[static_cast<size_t>(a)].R;
        st->P[static_cast<size_t>(a)](2, 2) = 1.0;  // (1 m/s^2)^2: the wind is unknown at start
      }
    }
  } else {
    const Eigen::Vector3d u = thrust_accel((0.5 * (st->b3_prev + b3)).normalized(), last_cmd);
    for (int a = 0; a < 3; ++a) {
      const size_t i = static_cast<size_t>(a);
      const AxisKalman& f = axes_[i];
      if (sensors_) {
        Eigen::Vector3d s = st->s.col(a);
        f.predict(u(a), &s, &st->P[i]);
        const Eigen::Vector3d prior = s;
        if (m->fix) f.correct(Eigen::Vector2d(m->p_W(a), m->v_W(a)), &s, &st->P[i]);
        out->correction_p_W(a) = s(0) - prior(0);
        out->correction_v_W(a) = s(1) - prior(1);
        st->s.col(a) = s;
      } else {
        const double d_raw = (truth.v_W(a) - f.F(1, 1) * st->v_prev(a) - f.B(1) * u(a)) / f.F(1, 2);
        st->s(2, a) += dt / disturbance_time_constant_s_ * (d_raw - st->s(2, a));
      }
    }
  }
  if (sensors_) {
    x.p_W = st->s.row(0).transpose();
    x.v_W = st->s.row(1).transpose();
  }
  out->accel_disturbance_W = st->s.row(2).transpose();
  st->v_prev = x.v_W;
  st->b3_prev = b3;
}

}  // namespace skein
