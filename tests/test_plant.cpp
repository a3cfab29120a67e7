// Plant oracles: equilibrium, closed-form free fall, documented rotor signs, invariants,
// and the hover linearization against finite differences of the nonlinear model.
#include <gtest/gtest.h>

#include "skein/plant/linearization.hpp"
#include "skein/plant/quadrotor.hpp"
#include "skein/plant/rotation.hpp"

using namespace skein::plant;

namespace {
constexpr double kDt = 1e-3;
constexpr double kTight = 1e-9;

QuadrotorState run(QuadrotorState s, const Eigen::Vector4d& cmd, const QuadrotorParams& p,
                   double t_end, const Environment& env = {}) {
  const int n = static_cast<int>(std::lround(t_end / kDt));
  for (int i = 0; i < n; ++i) s = step(s, cmd, p, env, kDt);
  return s;
}
}  // namespace

TEST(Quadrotor, DefaultParamsValidate) { EXPECT_NO_THROW(QuadrotorParams{}.validate()); }

TEST(Quadrotor, InvalidParamsAreRejectedByName) {
  QuadrotorParams p;
  p.mass_kg = std::nan("");
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = QuadrotorParams{};
  p.rotor_speed_max_radps = 100;  // cannot lift itself
  try {
    p.validate();
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rotor_speed_max_radps"), std::string::npos) << e.what();
  }
}

TEST(Quadrotor, HoverIsAnEquilibrium) {
  const QuadrotorParams p;
  const QuadrotorState s0 = QuadrotorState::hover(p, {1, 2, 3}, 0.7);
  const Eigen::Vector4d cmd = Eigen::Vector4d::Constant(p.hover_rotor_speed_radps());
  const auto xd = derivatives(s0.pack(), cmd, p, {});
  EXPECT_LT(xd.norm(), kTight) << xd.transpose();
  const QuadrotorState s1 = run(s0, cmd, p, 5.0);
  EXPECT_LT((s1.p_W - s0.p_W).norm(), 1e-8);
}

TEST(Quadrotor, FreeFallMatchesClosedForm) {
  QuadrotorParams p;
  p.linear_drag_kgps.setZero();
  const QuadrotorState s0 = QuadrotorState::hover(p, {0, 0, 100});
  const double t = 2.0;
  const QuadrotorState s1 = run(s0, Eigen::Vector4d::Zero(), p, t);
  EXPECT_NEAR(s1.p_W.z(), 100 - 0.5 * p.gravity_mps2 * t * t, 1e-9);
  EXPECT_NEAR(s1.v_W.z(), -p.gravity_mps2 * t, 1e-9);
}

TEST(Quadrotor, DragGivesTerminalVelocity) {
  const QuadrotorParams p;  // v_inf = m g / D
  const QuadrotorState s1 = run(QuadrotorState::hover(p, {0, 0, 0}), Eigen::Vector4d::Zero(), p, 30.0);
  EXPECT_NEAR(s1.v_W.z(), -p.mass_kg * p.gravity_mps2 / p.linear_drag_kgps.z(), 1e-3);
}

// Raising one rotor above hover: the documented sign of roll, pitch and yaw acceleration.
TEST(Quadrotor, EachRotorHasTheDocumentedEffect) {
  const QuadrotorParams p;
  const double h = p.hover_rotor_speed_radps();
  // rotor index -> expected sign of (w_dot_x, w_dot_y, w_dot_z)
  const int expected[4][3] = {{0, -1, +1},   // 1 front, CW: nose up, yaw left
                              {+1, 0, -1},   // 2 left, CCW: left side up (roll +), yaw right
                              {0, +1, +1},   // 3 back, CW: nose down (pitch +)
                              {-1, 0, -1}};  // 4 right, CCW: roll -
  for (int r = 0; r < 4; ++r) {
    Eigen::Vector4d cmd = Eigen::Vector4d::Constant(h);
    cmd(r) *= 1.05;
    const auto xd = derivatives(QuadrotorState::hover(p, {0, 0, 0}).pack(), cmd, p, {});
    const Eigen::Vector3d wd = xd.segment<3>(10);
    for (int a = 0; a < 3; ++a) {
      if (expected[r][a] == 0)
        EXPECT_NEAR(wd(a), 0.0, kTight) << "rotor " << r + 1 << " axis " << a;
      else
        EXPECT_GT(expected[r][a] * wd(a), 1e-3) << "rotor " << r + 1 << " axis " << a << " wd=" << wd(a);
    }
    EXPECT_GT(xd(5), 0.0) << "more thrust climbs";
  }
}

TEST(Quadrotor, PositivePitchAcceleratesForwardAndPositiveRollToTheRight) {
  const QuadrotorParams p;
  const Eigen::Vector4d cmd = Eigen::Vector4d::Constant(p.hover_rotor_speed_radps());
  QuadrotorState s = QuadrotorState::hover(p, {0, 0, 0});
  s.q_WB = quaternion_from_euler({0.0, 0.1, 0.0});
  EXPECT_GT(derivatives(s.pack(), cmd, p, {})(3), 0.5);
  s.q_WB = quaternion_from_euler({0.1, 0.0, 0.0});
  EXPECT_LT(derivatives(s.pack(), cmd, p, {})(4), -0.5);
}

TEST(Quadrotor, AllocationInvertsTheMixer) {
  const QuadrotorParams p;
  Wrench w;
  w.thrust_N = 5.0;
  w.torque_B << 0.02, -0.01, 0.003;
  const Wrench back = rotor_wrench(p, allocate_rotor_speeds(p, w));
  EXPECT_NEAR(back.thrust_N, w.thrust_N, 1e-12);
  EXPECT_LT((back.torque_B - w.torque_B).norm(), 1e-12);
}

TEST(Quadrotor, TorqueFreeSpinConservesAngularMomentumAndUnitQuaternion) {
  QuadrotorParams p;
  p.rotor_gyroscopic = false;
  p.linear_drag_kgps.setZero();
  QuadrotorState s = QuadrotorState::hover(p, {0, 0, 0});
  s.w_B << 1.0, 0.3, 2.0;  // a tumbling, asymmetric spin
  const Eigen::Vector4d zero = Eigen::Vector4d::Zero();
  const Eigen::Vector3d L0 = s.q_WB * p.inertia_kgm2.cwiseProduct(s.w_B);
  const double E0 = 0.5 * s.w_B.dot(p.inertia_kgm2.cwiseProduct(s.w_B));
  for (int i = 0; i < 10000; ++i) {
    s = step(s, zero, p, {}, kDt);
    ASSERT_NEAR(s.q_WB.norm(), 1.0, 1e-12);
  }
  const Eigen::Vector3d L1 = s.q_WB * p.inertia_kgm2.cwiseProduct(s.w_B);
  const double E1 = 0.5 * s.w_B.dot(p.inertia_kgm2.cwiseProduct(s.w_B));
  EXPECT_LT((L1 - L0).norm() / L0.norm(), 1e-9);
  EXPECT_NEAR(E1, E0, 1e-9 * E0);
}

TEST(Quadrotor, MotorLagIsFirstOrder) {
  QuadrotorParams p;
  p.motor_time_constant_s = 0.05;
  QuadrotorState s = QuadrotorState::hover(p, {0, 0, 0});
  s.rotor_speed_radps.setZero();
  const Eigen::Vector4d cmd = Eigen::Vector4d::Constant(500.0);
  s = run(s, cmd, p, 0.05);
  EXPECT_NEAR(s.rotor_speed_radps(0), 500.0 * (1 - std::exp(-1.0)), 1e-6);
}

// Central finite differences of derivatives() in the minimal state (p, v, ZYX angles, w).
TEST(Linearization, MatchesFiniteDifferencesOfThePlant) {
  const QuadrotorParams p;
  for (double yaw0 : {0.0, 0.6, -2.0}) {
    const LinearModel lin = linearize_hover(p, yaw0);
    auto f = [&](const Eigen::Matrix<double, 12, 1>& x, const Eigen::Vector4d& u) {
      QuadrotorState s;
      s.p_W = x.segment<3>(0);
      s.v_W = x.segment<3>(3);
      s.q_WB = quaternion_from_euler({x(6), x(7), yaw0 + x(8)});
      s.w_B = x.segment<3>(9);
      Wrench w;
      w.thrust_N = p.hover_thrust_N() + u(0);
      w.torque_B = u.tail<3>();
      const Eigen::Vector4d rotors = allocate_rotor_speeds(p, w);
      const auto xd = derivatives(s.pack(), rotors, p, {});
      // Euler rates from body rates: exact ZYX kinematics.
      const Euler e{x(6), x(7), 0};
      const double sr = std::sin(e.roll_rad), cr = std::cos(e.roll_rad);
      const double tp = std::tan(e.pitch_rad), cp = std::cos(e.pitch_rad);
      Eigen::Matrix3d W;
      W << 1, sr * tp, cr * tp, 0, cr, -sr, 0, sr / cp, cr / cp;
      Eigen::Matrix<double, 12, 1> out;
      out << xd.segment<3>(0), xd.segment<3>(3), W * s.w_B, xd.segment<3>(10);
      return out;
    };
    const Eigen::Matrix<double, 12, 1> x0 = Eigen::Matrix<double, 12, 1>::Zero();
    const Eigen::Vector4d u0 = Eigen::Vector4d::Zero();
    const double hx = 1e-6, hu = 1e-6;
    for (int j = 0; j < 12; ++j) {
      Eigen::Matrix<double, 12, 1> dx = Eigen::Matrix<double, 12, 1>::Zero();
      dx(j) = hx;
      const Eigen::Matrix<double, 12, 1> col = (f(x0 + dx, u0) - f(x0 - dx, u0)) / (2 * hx);
      for (int i = 0; i < 12; ++i)
        EXPECT_NEAR(lin.A(i, j), col(i), 1e-5) << "A(" << i << "," << j << ") yaw0=" << yaw0;
    }
    for (int j = 0; j < 4; ++j) {
      Eigen::Vector4d du = Eigen::Vector4d::Zero();
      du(j) = hu;
      const Eigen::Matrix<double, 12, 1> col = (f(x0, u0 + du) - f(x0, u0 - du)) / (2 * hu);
      for (int i = 0; i < 12; ++i)
        EXPECT_NEAR(lin.B(i, j), col(i), 1e-4 * std::max(1.0, std::abs(col(i))))
            << "B(" << i << "," << j << ") yaw0=" << yaw0;
    }
  }
}

TEST(Linearization, ZeroOrderHoldOfADoubleIntegratorIsExact) {
  LinearModel c{Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(2, 1)};
  c.A(0, 1) = 1.0;
  c.B(1, 0) = 1.0;
  const double T = 0.02;
  const LinearModel d = discretize_zoh(c, T);
  EXPECT_NEAR(d.A(0, 1), T, 1e-15);
  EXPECT_NEAR(d.B(0, 0), T * T / 2, 1e-15);
  EXPECT_NEAR(d.B(1, 0), T, 1e-15);
}

TEST(Rotation, EulerRoundTrip) {
  for (const Euler& e : {Euler{0.1, -0.2, 0.3}, Euler{-0.5, 0.4, -2.9}, Euler{0, 0, 0}}) {
    const Euler back = euler_from_quaternion(quaternion_from_euler(e));
    EXPECT_NEAR(back.roll_rad, e.roll_rad, 1e-12);
    EXPECT_NEAR(back.pitch_rad, e.pitch_rad, 1e-12);
    EXPECT_NEAR(back.yaw_rad, e.yaw_rad, 1e-12);
  }
}
