#include "skein/agent/lqt.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/LU>

namespace skein::agent {

void LqtSettings::validate(Eigen::Index outputs) const {
  if (preview_steps < 1 || preview_steps > 5000)
    throw std::invalid_argument("controller.lqt.preview_steps: must be in [1, 5000]");
  if (output_weights.size() != outputs || !output_weights.allFinite() ||
      (output_weights.array() < 0).any() || output_weights.sum() <= 0)
    throw std::invalid_argument("controller.lqt: output weights must be finite, >= 0, not all 0");
  if (!std::isfinite(input_weight) || input_weight <= 0)
    throw std::invalid_argument("controller.lqt.input_weight: must be finite and > 0");
}

Lqt::Lqt(const plant::LinearModel& d, const Eigen::MatrixXd& C, const LqtSettings& s)
    : settings_(s), A_(d.A), B_(d.B), C_(C) {
  settings_.validate(C_.rows());
  if (B_.cols() != 1) throw std::invalid_argument("Lqt: one input expected");
  const Eigen::MatrixXd Q = s.output_weights.asDiagonal();
  const Eigen::MatrixXd CtQC = C_.transpose() * Q * C_;
  const double R = s.input_weight;
  // (1) Riccati iteration from S = C^T Q C until it stops changing.
  S_ = CtQC;
  for (int it = 0; it < 100000; ++it) {
    const Eigen::MatrixXd K = (B_.transpose() * S_ * A_) / ((B_.transpose() * S_ * B_)(0, 0) + R);
    const Eigen::MatrixXd S_next = A_.transpose() * S_ * (A_ - B_ * K) + CtQC;
    const double change = (S_next - S_).norm();
    S_ = 0.5 * (S_next + S_next.transpose());
    if (change <= 1e-13 * S_.norm()) break;
  }
  const double denom = (B_.transpose() * S_ * B_)(0, 0) + R;
  K_ = (B_.transpose() * S_ * A_) / denom;
  Kv_ = B_.transpose() / denom;
  AclT_ = (A_ - B_ * K_).transpose();
  CtQ_ = C_.transpose() * Q;
  const Eigen::Index n = A_.rows();
  Vterm_ = (Eigen::MatrixXd::Identity(n, n) - AclT_).inverse() * CtQ_;
}

namespace {

/// (2)-(4) with the state and output sizes N, Q known at compile time when they can be
/// (the vertical model is 2 x 2: fixed-size products, no kernel calls); Eigen::Dynamic
/// otherwise. The same code either way.
template <int N, int Q>
double lqt_control(const Eigen::MatrixXd& A_, const Eigen::MatrixXd& B_, const Eigen::MatrixXd& K_,
                   const Eigen::MatrixXd& Kv_, const Eigen::MatrixXd& AclT_, const Eigen::MatrixXd& CtQ_,
                   const Eigen::MatrixXd& Vterm_, const Eigen::VectorXd& x_in,
                   const Eigen::Ref<const Eigen::MatrixXd>& refs,
                   Eigen::MatrixXd* predicted) {
  using Mn = Eigen::Matrix<double, N, N>;
  using Mq = Eigen::Matrix<double, N, Q>;
  using Vn = Eigen::Matrix<double, N, 1>;
  const Mn A = A_, AclT = AclT_;
  const Mq CtQ = CtQ_, Vterm = Vterm_;
  const Vn B = B_.col(0), K = K_.row(0).transpose(), Kv = Kv_.row(0).transpose(), x = x_in;
  const Eigen::Index N_ = refs.cols();
  // Fixed row counts on the column views too, so each column is a fixed-size vector.
  const Eigen::Map<const Eigen::Matrix<double, Q, Eigen::Dynamic>> r(refs.data(), refs.rows(), N_);
  thread_local Eigen::MatrixXd v_store;  // column j holds v(k+1+j)
  v_store.resize(A_.rows(), N_);
  Eigen::Map<Eigen::Matrix<double, N, Eigen::Dynamic>> v(v_store.data(), A_.rows(), N_);
  v.col(N_ - 1).noalias() = Vterm * r.col(N_ - 1);                    // (2)
  for (Eigen::Index j = N_ - 2; j >= 0; --j) {
    const Vn next = v.col(j + 1);
    v.col(j).noalias() = AclT * next + CtQ * r.col(j);                  // (3)
  }
  const double u0 = Kv.dot(v.col(0)) - K.dot(x);                        // (4)
  if (predicted) {
    predicted->resize(A_.rows(), N_);
    Eigen::Map<Eigen::Matrix<double, N, Eigen::Dynamic>> pred(predicted->data(), A_.rows(), N_);
    Vn xp = A * x + B * u0;
    pred.col(0) = xp;
    for (Eigen::Index j = 1; j < N_; ++j) {
      const double u = Kv.dot(v.col(j)) - K.dot(xp);
      xp = A * xp + B * u;
      pred.col(j) = xp;
    }
  }
  return u0;
}

}  // namespace

double Lqt::control(const Eigen::VectorXd& x, const Eigen::Ref<const Eigen::MatrixXd>& refs,
                    Eigen::MatrixXd* predicted) const {
  if (refs.cols() < 1 || refs.rows() != C_.rows()) throw std::invalid_argument("Lqt::control: bad preview");
  if (A_.rows() == 2 && C_.rows() == 2)
    return lqt_control<2, 2>(A_, B_, K_, Kv_, AclT_, CtQ_, Vterm_, x, refs, predicted);
  return lqt_control<Eigen::Dynamic, Eigen::Dynamic>(A_, B_, K_, Kv_, AclT_, CtQ_, Vterm_, x, refs, predicted);
}

}  // namespace skein::agent
