// Model predictive control on the augmented incremental model (control.md, "transformation
// of variables"), unconstrained QP solved in closed form with precomputed gains.
//
// Plant x_m(k+1) = A x_m(k) + B u(k), y = C x_m. Augmented state x(k) = [dx_m(k); y(k)]:
//   x(k+1) = [A 0; C A I] x(k) + [B; C B] du(k),   y(k) = [0 I] x(k)                 (1)
// Over Np steps with Nc moves:  Y = F x(k) + Phi dU,
//   F = [Ca Aa; Ca Aa^2; ...; Ca Aa^Np],  Phi(i, j) = Ca Aa^(i - j b) Ba  (i >= j b)   (2)
// with move blocking: move j is applied b = block_steps steps after move j-1 (b = 1 is the
// textbook form). Blocking lets Nc moves span the whole horizon, so that the predicted
// trajectory (which the leader hands to its followers) stays realistic to the end.
//   J = (Rs - Y)^T Qbar (Rs - Y) + dU^T Rbar dU                                        (3)
//   dU* = (Phi^T Qbar Phi + Rbar)^-1 Phi^T Qbar (Rs - F x(k))                          (4)
// Only the first move is applied (receding horizon); its gain rows are computed once:
//   du(k) = Kr Rs - Kx x(k),  Kr = first rows of (4)'s gain,  Kx = Kr F.
// The cache (settings, F, Phi, gains) is const after construction and may be shared by
// every axis and vehicle with the same model; per-axis memory lives in the caller.
#pragma once

#include <Eigen/Core>

#include "skein/plant/linearization.hpp"

namespace skein {

struct MpcSettings {
  int horizon_steps = 100;          // Np
  int control_moves = 10;           // Nc
  int block_steps = 1;              // b: steps between moves, (Nc - 1) b < Np
  Eigen::VectorXd output_weights;   // diag(Q) per output, size ny
  double move_weight = 1.0;         // diag(R) per move
  void validate(Eigen::Index outputs) const;  // throws std::invalid_argument
};

class IncrementalMpc {
 public:
  IncrementalMpc(const plant::LinearModel& discrete, const Eigen::MatrixXd& C,
                 const MpcSettings& settings);

  Eigen::Index states() const { return A_.rows(); }
  Eigen::Index outputs() const { return C_.rows(); }
  Eigen::Index inputs() const { return B_.cols(); }
  Eigen::Index augmented_states() const { return Aa_.rows(); }
  const MpcSettings& settings() const { return settings_; }

  /// Augmented state (1) from the current and previous plant states.
  Eigen::VectorXd augment(const Eigen::VectorXd& x_now, const Eigen::VectorXd& x_prev) const;
  void augment(const Eigen::Ref<const Eigen::VectorXd>& x_now, const Eigen::Ref<const Eigen::VectorXd>& x_prev,
               Eigen::VectorXd* x_aug) const;
  /// First optimal move du(k) from the gains; Rs stacks y(k+1..k+Np).
  Eigen::VectorXd first_move(const Eigen::VectorXd& x_aug, const Eigen::VectorXd& Rs) const;
  void first_move(const Eigen::VectorXd& x_aug, const Eigen::Ref<const Eigen::VectorXd>& Rs, Eigen::VectorXd* du) const;
  /// The whole optimal move sequence dU* of (4): G Rs - (G F) x.
  Eigen::VectorXd moves(const Eigen::VectorXd& x_aug, const Eigen::VectorXd& Rs) const;

  /// Predicted outputs Y = F x + Phi dU of (2).
  Eigen::VectorXd predict(const Eigen::VectorXd& x_aug, const Eigen::VectorXd& dU) const;
  /// moves() into a caller's workspace.
  void moves(const Eigen::VectorXd& x_aug, const Eigen::Ref<const Eigen::VectorXd>& Rs, Eigen::VectorXd* dU) const;
  /// Y of (2) for several problems on this model at once, one per column of x_aug, dU and
  /// Y (the leader's two horizontal axes), into a caller's workspace. It runs the model (1)
  /// forward, two columns side by side, instead of multiplying by F and Phi.
  void predict(const Eigen::Ref<const Eigen::MatrixXd>& x_aug, const Eigen::Ref<const Eigen::MatrixXd>& dU,
               Eigen::MatrixXd* Y) const;

  const Eigen::MatrixXd& F() const { return F_; }
  const Eigen::MatrixXd& Phi() const { return Phi_; }
  const Eigen::MatrixXd& Aa() const { return Aa_; }
  const Eigen::MatrixXd& Ba() const { return Ba_; }
  /// Hessian and weights of (3), for checking the closed form against a direct solve.
  const Eigen::MatrixXd& hessian() const { return H_; }
  const Eigen::VectorXd& qbar() const { return Qbar_; }

 private:
  MpcSettings settings_;
  Eigen::MatrixXd A_, B_, C_, Aa_, Ba_, Ca_, F_, Phi_, H_, GF_, Kr_, Kx_;
  // Row-major: the moves are Nc dot products of length Np q, each row read in order
  // (0.60 -> 0.45 us for the leader's two axes against column-major).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> G_;
  Eigen::VectorXd Qbar_;
};

}  // namespace skein
