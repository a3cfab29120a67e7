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

double Lqt::control(const Eigen::VectorXd& x, const Eigen::MatrixXd& refs,
                    Eigen::MatrixXd* predicted) const {
  const Eigen::Index N = refs.cols();
  if (N < 1 || refs.rows() != C_.rows()) throw std::invalid_argument("Lqt::control: bad preview");
  thread_local Eigen::MatrixXd v;  // column j holds v(k+1+j)
  v.resize(A_.rows(), N);
  v.col(N - 1).noalias() = Vterm_ * refs.col(N - 1);                        // (2)
  for (Eigen::Index j = N - 2; j >= 0; --j)
    v.col(j).noalias() = AclT_ * v.col(j + 1) + CtQ_ * refs.col(j);         // (3)
  const double u0 = Kv_.row(0).dot(v.col(0)) - K_.row(0).dot(x);           // (4)
  if (predicted) {
    predicted->resize(A_.rows(), N);
    predicted->col(0).noalias() = A_ * x + B_ * u0;
    for (Eigen::Index j = 1; j < N; ++j) {
      const double u = Kv_.row(0).dot(v.col(j)) - K_.row(0).dot(predicted->col(j - 1));
      predicted->col(j).noalias() = A_ * predicted->col(j - 1) + B_ * u;
    }
  }
  return u0;
}

}  // namespace skein::agent
