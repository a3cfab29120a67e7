#include "skein/control/lqt.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace skein {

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
  bool converged = false;
  for (int it = 0; it < kMaxRiccatiIterations && !converged; ++it) {
    const Eigen::MatrixXd K = (B_.transpose() * S_ * A_) / ((B_.transpose() * S_ * B_)(0, 0) + R);
    const Eigen::MatrixXd S_next = A_.transpose() * S_ * (A_ - B_ * K) + CtQC;
    const double change = (S_next - S_).norm();
    S_ = 0.5 * (S_next + S_next.transpose());
    const double size = S_.norm();  // infinite once S overflows: no solution, not convergence
    converged = std::isfinite(size) && change <= 1e-13 * size;
  }
  if (!converged)
    throw std::runtime_error("Lqt: the Riccati iteration did not converge in " +
                             std::to_string(kMaxRiccatiIterations) +
                             " iterations (is the model stabilizable with these weights?)");
  const double denom = (B_.transpose() * S_ * B_)(0, 0) + R;
  g_.K = (B_.transpose() * S_ * A_) / denom;
  g_.Kv = B_.transpose() / denom;
  g_.Acl = A_ - B_ * g_.K;
  g_.Acl2 = g_.Acl * g_.Acl;
  g_.AclT = g_.Acl.transpose();
  g_.AclT2 = g_.AclT * g_.AclT;
  g_.BKv = B_ * g_.Kv;
  g_.CtQ = C_.transpose() * Q;
  const Eigen::Index n = A_.rows();
  g_.Vterm = (Eigen::MatrixXd::Identity(n, n) - g_.AclT).inverse() * g_.CtQ;
}

namespace {

/// (2)-(5) with the state and output sizes N, Q known at compile time when they can be
/// (the vertical model is 2 x 2: fixed-size products, no kernel calls); Eigen::Dynamic
/// otherwise. The same code either way.
///
/// Both recursions are chains of one small matrix-vector product per step, so their
/// latency, not their arithmetic, sets the time. Each is taken two steps at a time,
///   v(j-2) = M^2 v(j) + (M c(j-1) + c(j-2)),   M = Acl^T, c(j) = C^T Q r(j)
///   x(j+2) = Acl^2 x(j) + (Acl e(j) + e(j+1)),  e(j) = B Kv v(j)
/// with the skipped step filled in beside the chain: half the chain's length, same result
/// up to rounding.
template <int N, int Q>
double lqt_control(const Lqt::Gains& g, const Eigen::Ref<const Eigen::VectorXd>& x_in,
                   const Eigen::Ref<const Eigen::MatrixXd>& refs, Eigen::MatrixXd* v_store,
                   Eigen::MatrixXd* predicted) {
  using Mn = Eigen::Matrix<double, N, N>;
  using Mq = Eigen::Matrix<double, N, Q>;
  using Vn = Eigen::Matrix<double, N, 1>;
  const Mn M = g.AclT, M2 = g.AclT2, Acl = g.Acl, Acl2 = g.Acl2, BKv = g.BKv;
  const Mq CtQ = g.CtQ, Vterm = g.Vterm;
  const Vn K = g.K.row(0).transpose(), Kv = g.Kv.row(0).transpose(), x = x_in;
  const Eigen::Index n = g.Acl.rows(), N_ = refs.cols();
  // Fixed row counts on the column views too, so each column is a fixed-size vector; the
  // outer stride is the caller's (a block of a taller matrix is read column by column).
  const Eigen::Map<const Eigen::Matrix<double, Q, Eigen::Dynamic>, 0, Eigen::OuterStride<>> r(
      refs.data(), refs.rows(), N_, Eigen::OuterStride<>(refs.outerStride()));
  v_store->resize(n, N_);  // column j holds v(k+1+j); no allocation when already this size
  Eigen::Map<Eigen::Matrix<double, N, Eigen::Dynamic>> v(v_store->data(), n, N_);
  Vn vj = Vterm * r.col(N_ - 1);                                        // (2)
  v.col(N_ - 1) = vj;
  Eigen::Index j = N_ - 1;
  for (; j >= 2; j -= 2) {                                              // (3)
    const Vn c1 = CtQ * r.col(j - 1), c0 = CtQ * r.col(j - 2);
    v.col(j - 1) = M * vj + c1;
    vj = M2 * vj + (M * c1 + c0);
    v.col(j - 2) = vj;
  }
  if (j == 1) v.col(0) = M * vj + CtQ * r.col(0);
  const double u0 = Kv.dot(v.col(0)) - K.dot(x);                        // (4)
  if (predicted) {
    predicted->resize(n, N_);
    Eigen::Map<Eigen::Matrix<double, N, Eigen::Dynamic>> pred(predicted->data(), n, N_);
    Vn xj = x;
    for (j = 0; j + 1 < N_; j += 2) {                                   // (5)
      const Vn e0 = BKv * v.col(j), e1 = BKv * v.col(j + 1);
      pred.col(j) = Acl * xj + e0;
      xj = Acl2 * xj + (Acl * e0 + e1);
      pred.col(j + 1) = xj;
    }
    if (j < N_) pred.col(j) = Acl * xj + BKv * v.col(j);
  }
  return u0;
}

}  // namespace

double Lqt::control(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& refs,
                    Workspace* ws, Eigen::MatrixXd* predicted) const {
  if (x.size() != A_.rows())
    throw std::invalid_argument("Lqt::control: state has " + std::to_string(x.size()) + " entries, the model " +
                                std::to_string(A_.rows()));
  if (refs.cols() < 1 || refs.rows() != C_.rows())
    throw std::invalid_argument("Lqt::control: preview is " + std::to_string(refs.rows()) + " x " +
                                std::to_string(refs.cols()) + ", expected " + std::to_string(C_.rows()) +
                                " rows and at least one column");
  if (A_.rows() == 2 && C_.rows() == 2) return lqt_control<2, 2>(g_, x, refs, &ws->v, predicted);
  return lqt_control<Eigen::Dynamic, Eigen::Dynamic>(g_, x, refs, &ws->v, predicted);
}

}  // namespace skein
