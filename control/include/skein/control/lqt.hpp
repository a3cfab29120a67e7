// Discrete linear quadratic tracker (control.md), used as the vertical MPC.
//
// x(k+1) = A x + B u,  z = C x,  J = sum (z - r)^T Q (z - r) + u^T R u.
// Steady-state Riccati solution S (iterated to convergence; the constructor throws
// std::runtime_error when it has not converged after kMaxRiccatiIterations):
//   K = (B^T S B + R)^-1 B^T S A,   S = A^T S (A - B K) + C^T Q C               (1)
// Affine (reference) term over a preview r(k+1..k+N):
//   v(N) = (I - Acl^T)^-1 C^T Q r(N)    (reference held after the preview)      (2)
//   v(j) = Acl^T v(j+1) + C^T Q r(j),   Acl = A - B K                          (3)
//   u(k) = -K x(k) + Kv v(k+1),         Kv = (B^T S B + R)^-1 B^T              (4)
// Predicted closed loop under the inputs (4) the tracker would apply:
//   x(k+1+j) = Acl x(k+j) + B Kv v(k+1+j)                                        (5)
// Departure from control.md: the steady-state gain with the v-recursion (one of its two
// options) and the terminal condition (2) instead of v(N) = C^T P r(N), so that a constant
// reference that is an equilibrium is tracked with zero error.
#pragma once

#include <Eigen/Core>

#include "skein/plant/linearization.hpp"

namespace skein {

struct LqtSettings {
  int preview_steps = 100;
  Eigen::VectorXd output_weights;  // diag(Q)
  double input_weight = 1.0;       // R (single input)
  void validate(Eigen::Index outputs) const;
};

class Lqt {
 public:
  static constexpr int kMaxRiccatiIterations = 100000;

  Lqt(const plant::LinearModel& discrete, const Eigen::MatrixXd& C, const LqtSettings& s);

  const Eigen::MatrixXd& gain() const { return g_.K; }
  const Eigen::MatrixXd& riccati() const { return S_; }
  const LqtSettings& settings() const { return settings_; }

  /// The caller's scratch for control(): the v(j) of (3), one column per preview step.
  /// Sized on first use; a control() with the same preview length then does not allocate.
  struct Workspace {
    Eigen::MatrixXd v;
  };

  /// u(k) from (2)-(4); column j of refs is r(k+1+j), j = 0..N-1 (any outer stride: a block
  /// of a larger matrix is read as such). Optionally fills the predicted closed-loop states
  /// x(k+1..k+N) of (5) as columns. Throws std::invalid_argument when x has not one entry
  /// per state or refs not one row per output.
  double control(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& refs,
                 Workspace* ws, Eigen::MatrixXd* predicted = nullptr) const;
  /// The same with a workspace of its own (allocates: for tests and one-off uses).
  double control(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& refs,
                 Eigen::MatrixXd* predicted = nullptr) const {
    Workspace ws;
    return control(x, refs, &ws, predicted);
  }

  /// What control() needs, computed once: the recursions' matrices and their squares.
  struct Gains {
    Eigen::MatrixXd K, Kv, Acl, Acl2, AclT, AclT2, BKv, CtQ, Vterm;
  };

 private:
  LqtSettings settings_;
  Eigen::MatrixXd A_, B_, C_, S_;
  Gains g_;
};

}  // namespace skein
