// MPC and LQT oracles: the closed-form gain against an independent least-squares solve,
// offset-free tracking under model mismatch, the LQT gain against a DARE solved by the
// structured doubling algorithm, and the inner-loop model built from the linearization.
#include <gtest/gtest.h>

#include <Eigen/QR>

#include "skein/control/attitude.hpp"
#include "skein/control/lqt.hpp"
#include "skein/control/mpc.hpp"
#include "skein/plant/linearization.hpp"

using namespace skein;
using skein::IncrementalMpc;

namespace {

plant::LinearModel vertical_discrete() {
  return plant::discretize_zoh(skein::vertical_model({}), 0.02);
}

plant::LinearModel horizontal_model(double dt = 0.02) {
  return plant::discretize_zoh(skein::inner_loop_model({}, {}), dt);
}

Eigen::MatrixXd pos_vel_C() {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 4);
  C(0, 0) = C(1, 1) = 1.0;
  return C;
}

skein::MpcSettings settings(int Np, int Nc, int b) {
  skein::MpcSettings s;
  s.horizon_steps = Np;
  s.control_moves = Nc;
  s.block_steps = b;
  s.output_weights = Eigen::Vector2d(1.0, 0.5);
  s.move_weight = 5.0;
  return s;
}

// Y for a move sequence by simulating the augmented model step by step (no F, no Phi).
Eigen::VectorXd simulate_outputs(const IncrementalMpc& mpc, const Eigen::VectorXd& x0,
                                 const Eigen::VectorXd& dU, int b) {
  const int Np = mpc.settings().horizon_steps;
  const Eigen::Index q = mpc.outputs();
  Eigen::VectorXd x = x0, Y(Np * q);
  for (int i = 0; i < Np; ++i) {
    double du = 0.0;
    if (i % b == 0 && i / b < dU.size()) du = dU(i / b);
    x = mpc.Aa() * x + mpc.Ba() * du;
    Y.segment(i * q, q) = x.tail(q);
  }
  return Y;
}

}  // namespace

TEST(Mpc, PredictionMatchesStepBySimulation) {
  for (int b : {1, 10}) {
    const IncrementalMpc mpc(horizontal_model(), pos_vel_C(), settings(100, 10, b));
    const Eigen::VectorXd x0 = Eigen::VectorXd::Random(mpc.augmented_states());
    const Eigen::VectorXd dU = Eigen::VectorXd::Random(10);
    const Eigen::VectorXd sim = simulate_outputs(mpc, x0, dU, b);
    EXPECT_LT((mpc.predict(x0, dU) - sim).norm(), 1e-9) << "b=" << b;
    // The forward recursion used by the leader: one column, and two (the leader's axes,
    // computed side by side), each column its own problem.
    Eigen::MatrixXd Y;
    mpc.predict(x0, dU, &Y);
    EXPECT_LT((Y.col(0) - sim).norm(), 1e-9) << "b=" << b;
    const Eigen::VectorXd x1 = Eigen::VectorXd::Random(mpc.augmented_states());
    const Eigen::VectorXd dU1 = Eigen::VectorXd::Random(10);
    Eigen::MatrixXd X2(x0.size(), 2), dU2(10, 2);
    X2 << x0, x1;
    dU2 << dU, dU1;
    mpc.predict(X2, dU2, &Y);
    EXPECT_LT((Y.col(0) - sim).norm(), 1e-9) << "b=" << b;
    EXPECT_LT((Y.col(1) - mpc.predict(x1, dU1)).norm(), 1e-9) << "b=" << b;  // against F x + Phi dU
    Eigen::VectorXd moves(10);
    mpc.moves(x0, sim, &moves);
    EXPECT_LT((moves - mpc.moves(x0, sim)).norm(), 1e-12) << "b=" << b;
  }
  // Sizes other than the horizontal model's take the general-size path: the vertical model
  // (2 states, both measured), three problems, an odd horizon.
  const IncrementalMpc vz(vertical_discrete(), Eigen::MatrixXd::Identity(2, 2), settings(37, 4, 9));
  const Eigen::MatrixXd X3 = Eigen::MatrixXd::Random(vz.augmented_states(), 3);
  const Eigen::MatrixXd dU3 = Eigen::MatrixXd::Random(4, 3);
  Eigen::MatrixXd Y3;
  vz.predict(X3, dU3, &Y3);
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd x = X3.col(c), du = dU3.col(c);
    EXPECT_LT((Y3.col(c) - vz.predict(x, du)).norm(), 1e-9) << "column " << c;
    EXPECT_LT((Y3.col(c) - simulate_outputs(vz, x, du, 9)).norm(), 1e-9) << "column " << c;
  }
}

TEST(Mpc, PrecomputedGainEqualsDirectQpSolve) {
  for (int b : {1, 10}) {
    const IncrementalMpc mpc(horizontal_model(), pos_vel_C(), settings(100, 10, b));
    const Eigen::Index na = mpc.augmented_states(), Nc = 10;
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd x0 = Eigen::VectorXd::Random(na);
      const Eigen::VectorXd Rs = 3.0 * Eigen::VectorXd::Random(200);
      // Independent: build Phi column by column from simulated unit moves, then solve
      // min |sqrt(Q)(Rs - Y)|^2 + R |dU|^2 as a stacked least-squares problem by QR.
      const Eigen::VectorXd free = simulate_outputs(mpc, x0, Eigen::VectorXd::Zero(Nc), b);
      Eigen::MatrixXd Phi(200, Nc);
      for (Eigen::Index j = 0; j < Nc; ++j) {
        Eigen::VectorXd e = Eigen::VectorXd::Zero(Nc);
        e(j) = 1.0;
        Phi.col(j) = simulate_outputs(mpc, Eigen::VectorXd::Zero(na), e, b);
      }
      const Eigen::VectorXd sq = mpc.qbar().cwiseSqrt();
      Eigen::MatrixXd M(200 + Nc, Nc);
      M << sq.asDiagonal() * Phi, std::sqrt(5.0) * Eigen::MatrixXd::Identity(Nc, Nc);
      Eigen::VectorXd rhs(200 + Nc);
      rhs << sq.cwiseProduct(Rs - free), Eigen::VectorXd::Zero(Nc);
      const Eigen::VectorXd dU = M.colPivHouseholderQr().solve(rhs);
      EXPECT_NEAR(mpc.first_move(x0, Rs)(0), dU(0), 1e-9 * std::max(1.0, std::abs(dU(0))));
      EXPECT_LT((mpc.moves(x0, Rs) - dU).norm(), 1e-8 * std::max(1.0, dU.norm()));
    }
  }
}

TEST(Mpc, InvalidSettingsAreRejected) {
  const auto m = horizontal_model();
  auto bad = [&](skein::MpcSettings s) {
    EXPECT_THROW(IncrementalMpc(m, pos_vel_C(), s), std::invalid_argument);
  };
  auto s = settings(100, 10, 10);
  s.horizon_steps = 0; bad(s);
  s = settings(100, 10, 12); bad(s);          // last move after the horizon
  s = settings(100, 101, 1); bad(s);
  s = settings(100, 10, 10); s.move_weight = 0; bad(s);
  s = settings(100, 10, 10); s.output_weights = Eigen::Vector2d(std::nan(""), 1); bad(s);
  s = settings(100, 10, 10); s.output_weights = Eigen::Vector3d(1, 1, 1); bad(s);
}

// The embedded integrator: a constant reference is tracked with zero steady-state error
// even when the true plant differs from the model (20% input gain error) and a constant
// disturbance enters at the input (a tilt bias: a steady horizontal force).
TEST(Mpc, ClosedLoopTracksAConstantReferenceWithZeroSteadyStateError) {
  const plant::LinearModel model = horizontal_model();
  const IncrementalMpc mpc(model, pos_vel_C(), settings(100, 10, 10));
  plant::LinearModel truth = model;
  truth.B *= 1.2;
  const double tilt_bias = 0.01;
  Eigen::Vector4d x = Eigen::Vector4d::Zero(), x_prev = x;
  double u = 0;
  Eigen::VectorXd Rs(200);
  for (int i = 0; i < 100; ++i) Rs.segment<2>(2 * i) << 5.0, 0.0;
  for (int k = 0; k < 3000; ++k) {
    u += mpc.first_move(mpc.augment(x, x_prev), Rs)(0);
    x_prev = x;
    x = truth.A * x + truth.B * (u + tilt_bias);
  }
  EXPECT_NEAR(x(0), 5.0, 1e-6) << "u=" << u << " x=" << x.transpose();
  EXPECT_NEAR(x(1), 0.0, 1e-6);
  EXPECT_NEAR(u, -tilt_bias, 1e-6);
}

namespace {
// The vertical tracker with the default weights Q = diag(10, 1), R = 1.
skein::Lqt vertical_lqt(const plant::LinearModel& d) {
  skein::LqtSettings s;
  s.output_weights = Eigen::Vector2d(10.0, 1.0);
  s.input_weight = 1.0;
  return skein::Lqt(d, Eigen::MatrixXd::Identity(2, 2), s);
}

// Structured doubling algorithm for the DARE X = A'XA - A'XB (B'XB + R)^-1 B'XA + Q.
Eigen::MatrixXd dare_sda(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& Q, double R) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd Ak = A, G = B * B.transpose() / R, H = Q;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  for (int it = 0; it < 60; ++it) {
    const Eigen::MatrixXd W = (I + G * H).inverse();
    const Eigen::MatrixXd A1 = Ak * W * Ak;
    const Eigen::MatrixXd G1 = G + Ak * W * G * Ak.transpose();
    const Eigen::MatrixXd H1 = H + Ak.transpose() * H * W * Ak;
    Ak = A1; G = G1; H = H1;
  }
  return H;
}
}  // namespace

TEST(Lqt, SteadyStateGainEqualsDiscreteRiccatiSolution) {
  const plant::LinearModel d = vertical_discrete();
  const skein::Lqt lqt = vertical_lqt(d);
  const Eigen::MatrixXd X = dare_sda(d.A, d.B, Eigen::Vector2d(10.0, 1.0).asDiagonal(), 1.0);
  EXPECT_LT((lqt.riccati() - X).norm(), 1e-8 * X.norm()) << lqt.riccati() << "\n" << X;
  const Eigen::MatrixXd K = (d.B.transpose() * X * d.A) / ((d.B.transpose() * X * d.B)(0, 0) + 1.0);
  EXPECT_LT((lqt.gain() - K).norm(), 1e-8 * K.norm());
}

TEST(Lqt, TracksAConstantAltitudeExactlyAndARampWithBoundedLag) {
  const plant::LinearModel d = vertical_discrete();
  const skein::Lqt lqt = vertical_lqt(d);
  Eigen::MatrixXd refs(2, 100);
  refs.row(0).setConstant(12.0);
  refs.row(1).setZero();
  Eigen::Vector2d x(10.0, 0.0);
  for (int k = 0; k < 2000; ++k) x = d.A * x + d.B * lqt.control(x, refs);
  EXPECT_NEAR(x(0), 12.0, 1e-9);
  // Ramp at 1 m/s with preview: the lag stays small.
  x << 0.0, 1.0;
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    for (int j = 0; j < 100; ++j) refs.col(j) << (k + 1 + j) * 0.02, 1.0;
    x = d.A * x + d.B * lqt.control(x, refs);
    worst = std::max(worst, std::abs(x(0) - (k + 1) * 0.02));
  }
  // Without integral action the LQT lags a ramp by a bounded amount (the input it needs
  // against drag is not free): 0.026 m at 1 m/s with these weights.
  EXPECT_LT(worst, 0.03);
}

TEST(Lqt, PredictedTrajectoryIsWhatTheTrackerWouldFly) {
  const plant::LinearModel d = vertical_discrete();
  const skein::Lqt lqt = vertical_lqt(d);
  for (const Eigen::Index N : {100, 37}) {  // even and odd: every tail of the two-step recursions
    Eigen::MatrixXd refs(2, N);
    for (Eigen::Index j = 0; j < N; ++j) {
      const double a = 0.05 * static_cast<double>(j);
      refs.col(j) << std::sin(a), 0.05 * std::cos(a) / 0.02;
    }
    Eigen::MatrixXd pred;
    Eigen::Vector2d x(0.3, -0.1);
    lqt.control(x, refs, &pred);
    ASSERT_EQ(pred.cols(), N);
    // The first predicted state is the true next state under the applied input.
    const Eigen::Vector2d x1 = d.A * x + d.B * lqt.control(x, refs);
    EXPECT_LT((pred.col(0) - x1).norm(), 1e-12);
    // The whole prediction is the receding-horizon closed loop when the preview slides one
    // step at a time and holds its last sample (which terminal condition (2) assumes):
    // flying the tracker step by step retraces it.
    Eigen::MatrixXd window = refs;
    Eigen::VectorXd xs = x;
    for (Eigen::Index j = 0; j < N; ++j) {
      xs = d.A * xs + d.B * lqt.control(xs, window);
      EXPECT_LT((pred.col(j) - xs).norm(), 1e-9) << "N " << N << " step " << j;
      window.leftCols(N - 1) = window.rightCols(N - 1).eval();
    }
  }
}

TEST(InnerLoop, ModelIsTheLinearizationWithThePdClosed) {
  const plant::QuadrotorParams vp;
  const skein::AttitudeParams ap;
  const plant::LinearModel m = skein::inner_loop_model(vp, ap);
  EXPECT_NEAR(m.A(1, 2), vp.gravity_mps2, 1e-12);                 // v' = g tilt
  EXPECT_NEAR(m.A(1, 1), -vp.linear_drag_kgps.x() / vp.mass_kg, 1e-12);
  EXPECT_NEAR(m.A(3, 2), -ap.tilt_kp_per_s2, 1e-9);               // tilt'' = kp (u - tilt) - kd tilt'
  EXPECT_NEAR(m.A(3, 3), -ap.tilt_kd_per_s, 1e-9);
  EXPECT_NEAR(m.B(3, 0), ap.tilt_kp_per_s2, 1e-9);
}

TEST(Attitude, TiltToAttitudeInvertsTheThrustDirection) {
  for (double yaw : {0.0, 0.8, -2.5}) {
    for (const Eigen::Vector2d& tilt : {Eigen::Vector2d(0.1, -0.2), Eigen::Vector2d(-0.3, 0.05)}) {
      plant::QuadrotorState s;
      const plant::Euler e = skein::tilt_to_attitude(tilt, yaw);
      s.q_WB = plant::quaternion_from_euler(e);
      EXPECT_LT((skein::world_tilt(s).tilt - tilt).norm(), 1e-12) << "yaw " << yaw;
    }
  }
}

TEST(Attitude, WorldTiltRateMatchesFiniteDifference) {
  plant::QuadrotorState s;
  s.q_WB = plant::quaternion_from_euler({0.1, -0.15, 0.7});
  s.w_B << 0.3, -0.2, 0.5;
  const double h = 1e-6;
  plant::QuadrotorState s2 = s;
  s2.q_WB = (s.q_WB * Eigen::Quaterniond(Eigen::AngleAxisd(h * s.w_B.norm(), s.w_B.normalized())));
  const Eigen::Vector2d fd = (skein::world_tilt(s2).tilt - skein::world_tilt(s).tilt) / h;
  EXPECT_LT((skein::world_tilt(s).rate_per_s - fd).norm(), 1e-5);
}

TEST(Attitude, LimitTiltCapsTheMagnitudeOnly) {
  const double lim = 20.0 * M_PI / 180.0;
  const Eigen::Vector2d big(1.0, 1.0);
  const Eigen::Vector2d out = skein::limit_tilt(big, lim);
  EXPECT_NEAR(out.norm(), std::tan(lim), 1e-12);
  EXPECT_NEAR(out.x(), out.y(), 1e-12);
  EXPECT_EQ(skein::limit_tilt(Eigen::Vector2d(0.1, 0), lim), Eigen::Vector2d(0.1, 0));
}
