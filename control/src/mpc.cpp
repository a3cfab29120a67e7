#include "skein/control/mpc.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace skein {

void MpcSettings::validate(Eigen::Index outputs) const {
  if (horizon_steps < 1 || horizon_steps > 1000)
    throw std::invalid_argument("controller.mpc.horizon_steps: must be in [1, 1000]");
  if (control_moves < 1 || control_moves > horizon_steps)
    throw std::invalid_argument("controller.mpc.control_moves: must be in [1, horizon_steps]");
  if (block_steps < 1 || (control_moves - 1) * block_steps >= horizon_steps)
    throw std::invalid_argument("controller.mpc.block_steps: moves must start inside the horizon");
  if (output_weights.size() != outputs)
    throw std::invalid_argument("controller.mpc: one output weight per output is required");
  if (!output_weights.allFinite() || (output_weights.array() < 0).any() ||
      output_weights.sum() <= 0)
    throw std::invalid_argument("controller.mpc: output weights must be finite, >= 0, not all 0");
  if (!std::isfinite(move_weight) || move_weight <= 0)
    throw std::invalid_argument("controller.mpc.move_weight: must be finite and > 0");
}

IncrementalMpc::IncrementalMpc(const plant::LinearModel& d, const Eigen::MatrixXd& C,
                               const MpcSettings& s)
    : settings_(s), A_(d.A), B_(d.B), C_(C) {
  const Eigen::Index n = A_.rows(), m = B_.cols(), q = C_.rows();
  if (C_.cols() != n) throw std::invalid_argument("IncrementalMpc: C must have one column per state");
  settings_.validate(q);
  const int Np = s.horizon_steps, Nc = s.control_moves, b = s.block_steps;

  // (1) augmented model
  Aa_ = Eigen::MatrixXd::Zero(n + q, n + q);
  Aa_.topLeftCorner(n, n) = A_;
  Aa_.bottomLeftCorner(q, n) = C_ * A_;
  Aa_.bottomRightCorner(q, q).setIdentity();
  Ba_ = Eigen::MatrixXd::Zero(n + q, m);
  Ba_.topRows(n) = B_;
  Ba_.bottomRows(q) = C_ * B_;
  Ca_ = Eigen::MatrixXd::Zero(q, n + q);
  Ca_.rightCols(q).setIdentity();

  // (2) prediction matrices
  F_.resize(Np * q, n + q);
  Eigen::MatrixXd CaAi = Ca_;  // Ca Aa^i, i from 0
  std::vector<Eigen::MatrixXd> markov;  // Ca Aa^i Ba
  markov.reserve(Np);
  for (int i = 0; i < Np; ++i) {
    markov.push_back(CaAi * Ba_);
    CaAi = CaAi * Aa_;
    F_.middleRows(i * q, q) = CaAi;
  }
  Phi_ = Eigen::MatrixXd::Zero(Np * q, Nc * m);
  for (int i = 0; i < Np; ++i)
    for (int j = 0; j * b <= i && j < Nc; ++j) Phi_.block(i * q, j * m, q, m) = markov[i - j * b];

  // (3)-(4) weights and closed-form gain
  Qbar_ = s.output_weights.replicate(Np, 1);
  H_ = Phi_.transpose() * Qbar_.asDiagonal() * Phi_;
  H_.diagonal().array() += s.move_weight;
  G_ = H_.llt().solve(Phi_.transpose() * Qbar_.asDiagonal());
  GF_ = G_ * F_;
  Kr_ = G_.topRows(m);
  Kx_ = GF_.topRows(m);
}

Eigen::VectorXd IncrementalMpc::augment(const Eigen::VectorXd& x_now,
                                        const Eigen::VectorXd& x_prev) const {
  Eigen::VectorXd xa;
  augment(x_now, x_prev, &xa);
  return xa;
}

void IncrementalMpc::augment(const Eigen::Ref<const Eigen::VectorXd>& x_now,
                             const Eigen::Ref<const Eigen::VectorXd>& x_prev, Eigen::VectorXd* xa) const {
  xa->resize(augmented_states());
  xa->head(A_.rows()) = x_now - x_prev;
  xa->tail(C_.rows()).noalias() = C_ * x_now;
}

Eigen::VectorXd IncrementalMpc::first_move(const Eigen::VectorXd& x_aug,
                                           const Eigen::VectorXd& Rs) const {
  Eigen::VectorXd du;
  first_move(x_aug, Rs, &du);
  return du;
}

void IncrementalMpc::first_move(const Eigen::VectorXd& x_aug, const Eigen::Ref<const Eigen::VectorXd>& Rs,
                                Eigen::VectorXd* du) const {
  du->noalias() = Kr_ * Rs;
  du->noalias() -= Kx_ * x_aug;
}

Eigen::VectorXd IncrementalMpc::moves(const Eigen::VectorXd& x_aug,
                                      const Eigen::VectorXd& Rs) const {
  return G_ * Rs - GF_ * x_aug;
}

Eigen::VectorXd IncrementalMpc::predict(const Eigen::VectorXd& x_aug,
                                        const Eigen::VectorXd& dU) const {
  return F_ * x_aug + Phi_ * dU;
}

void IncrementalMpc::moves(const Eigen::VectorXd& x, const Eigen::Ref<const Eigen::VectorXd>& Rs,
                           Eigen::VectorXd* dU) const {
  dU->noalias() = G_ * Rs;
  dU->noalias() -= GF_ * x;
}

namespace {

/// Y of (2) for K independent problems, one per column, by running the plant part of (1):
///   dx(i+1) = A dx(i) + B du(i),  y(i+1) = y(i) + C dx(i+1),  du(i) = move j at i = j b
/// (zero between moves). Two columns per pass, so that their recursions, each a chain of
/// small products, overlap. N, Q, M fixed at compile time when they can be (the
/// horizontal model: 4 states, 2 outputs, 1 input), Eigen::Dynamic otherwise; the same
/// code either way.
template <int N, int Q, int M>
void predict_by_recursion(const Eigen::MatrixXd& A_, const Eigen::MatrixXd& B_, const Eigen::MatrixXd& C_,
                          const MpcSettings& s, const Eigen::Ref<const Eigen::MatrixXd>& X,
                          const Eigen::Ref<const Eigen::MatrixXd>& dU, Eigen::MatrixXd* Y) {
  using VN = Eigen::Matrix<double, N, 1>;
  using VQ = Eigen::Matrix<double, Q, 1>;
  const Eigen::Index n = A_.rows(), q = C_.rows(), m = B_.cols(), k = X.cols();
  const Eigen::Matrix<double, N, N> A = A_;
  const Eigen::Matrix<double, N, M> B = B_;
  const Eigen::Matrix<double, Q, N> C = C_;
  Y->resize(static_cast<Eigen::Index>(s.horizon_steps) * q, k);
  for (Eigen::Index c0 = 0; c0 < k; c0 += 2) {
    const Eigen::Index c1 = std::min(c0 + 1, k - 1);
    VN d0 = X.col(c0).head(n), d1 = X.col(c1).head(n);
    VQ y0 = X.col(c0).tail(q), y1 = X.col(c1).tail(q);
    double* out0 = Y->col(c0).data();
    double* out1 = Y->col(c1).data();
    for (int i = 0, j = 0; i < s.horizon_steps; ++i) {
      VN a0 = A * d0, a1 = A * d1;
      if (j < s.control_moves && i == j * s.block_steps) {
        a0.noalias() += B * dU.col(c0).segment(j * m, m);
        a1.noalias() += B * dU.col(c1).segment(j * m, m);
        ++j;
      }
      d0 = a0;
      d1 = a1;
      y0.noalias() += C * d0;
      y1.noalias() += C * d1;
      Eigen::Map<VQ>(out0 + i * q, q) = y0;  // a Map of size Q: a fixed-size store
      Eigen::Map<VQ>(out1 + i * q, q) = y1;
    }
  }
}

}  // namespace

void IncrementalMpc::predict(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::MatrixXd>& dU,
                             Eigen::MatrixXd* Y) const {
  if (X.rows() != augmented_states() || dU.rows() != settings_.control_moves * inputs() || dU.cols() != X.cols())
    throw std::invalid_argument("IncrementalMpc::predict: one augmented state and one move sequence per column");
  if (A_.rows() == 4 && C_.rows() == 2 && B_.cols() == 1)
    predict_by_recursion<4, 2, 1>(A_, B_, C_, settings_, X, dU, Y);
  else
    predict_by_recursion<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>(A_, B_, C_, settings_, X, dU, Y);
}

}  // namespace skein
