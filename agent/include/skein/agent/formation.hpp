// Formation geometry: patterns, their schedule, the tangential frame, the leader-generated
// desired trajectories, and the followers' consensus correction.
//
// Tangential frame at leader sample j: t = unit(v_L,xy) while |v_L,xy| >= v_min and v_L
// does not point against the reference path (dot(v_L, t_path) > 0); otherwise t = t_path,
// the reference path's tangent at that time, which is defined everywhere, so the frame never
// flips. n = e3 x t (left). Follower i with offset o_i = (a_i along, c_i cross, h_i up):
//   p_i,des = p_L + a_i t + c_i n + h_i e3                                        (1)
//   v_i,des = v_L + psi_dot e3 x (a_i t + c_i n)    (psi: heading of t)           (2)
// Pattern changes blend offsets with a smoothstep over transition_s:
//   o(t) = o_old + (3 s^2 - 2 s^3)(o_new - o_old),  s = (t - t_change) / transition_s
// Consensus (control.md): follower i shifts its MPC reference by
//   c_i = gamma * sum_j a_ij (e_j - e_i)        (horizontal components)           (3)
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "skein/agent/messages.hpp"

namespace skein::agent {

struct Pattern {
  std::string name;
  std::map<int, Eigen::Vector3d> offsets_m;  // follower id -> (along, cross, up)
};

struct PatternChange {
  double t_s = 0.0;
  std::string pattern;
  double transition_s = 5.0;
};

class FormationSchedule {
 public:
  FormationSchedule() = default;
  /// Throws std::invalid_argument when a pattern is unknown or changes are unordered.
  FormationSchedule(std::vector<Pattern> patterns, const std::string& initial,
                    std::vector<PatternChange> changes);
  Eigen::Vector3d offset(int follower_id, double t_s) const;
  /// A follower's slot in the initial pattern and after each change (empty: none).
  const std::vector<Eigen::Vector3d>& slots(int follower_id) const;
  /// The blended offset at t of a follower's slots().
  Eigen::Vector3d blend(const std::vector<Eigen::Vector3d>& slots, double t_s) const;
  /// True while a pattern change is blending.
  bool changing(double t_s) const;
  /// True when no change blends anywhere in [t0, t1]: every offset is constant there.
  bool fixed_over(double t0_s, double t1_s) const;
  const std::vector<PatternChange>& changes() const { return changes_; }

 private:
  std::vector<PatternChange> changes_;
  std::map<int, std::vector<Eigen::Vector3d>> slots_;  // follower -> slot per pattern in use
};

/// Equation (1) for a horizontal tangent t.
Eigen::Vector3d formation_point(const Eigen::Vector3d& p_L, const Eigen::Vector2d& tangent,
                                const Eigen::Vector3d& offset);

/// The tangent rule above.
inline Eigen::Vector2d formation_tangent(const Eigen::Vector2d& v_L_xy, const Eigen::Vector2d& path_tangent,
                                         double min_speed_mps) {
  const double speed = v_L_xy.norm();
  if (speed >= min_speed_mps && v_L_xy.dot(path_tangent) > 0) return v_L_xy / speed;
  return path_tangent;
}

/// The leader's trajectory over the horizon, samples j = 0..Np at t0 + j dt, in the world
/// frame: per axis one 2 x (Np + 1) block, row 0 position (m), row 1 velocity (m/s) (the
/// layout in which the MPC and the LQT predict, so that it fills by block copies).
struct LeaderTrajectory {
  Eigen::Matrix<double, 2, Eigen::Dynamic> x, y, z;
  void resize(Eigen::Index samples) {
    x.resize(2, samples);
    y.resize(2, samples);
    z.resize(2, samples);
  }
  Eigen::Index samples() const { return x.cols(); }
  void set(Eigen::Index j, const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W) {
    x.col(j) << p_W.x(), v_W.x();
    y.col(j) << p_W.y(), v_W.y();
    z.col(j) << p_W.z(), v_W.z();
  }
};

/// Fills each follower's reference from the leader's trajectory and its tangents (one per
/// sample): equations (1)-(2).
void generate_references(const LeaderTrajectory& leader, const std::vector<Eigen::Vector2d>& tangents,
                         double t0_s, double dt_s, const FormationSchedule& schedule,
                         std::vector<FormationRefMsg>* refs);

struct ConsensusParams {
  double gain = 0.3;   // gamma
  double max_difference_m = 0.5;  // each |e_j - e_i| is clipped to this (saturated consensus)
  bool all_to_all = true;
  std::map<int, std::vector<int>> neighbours;  // used when !all_to_all
  void validate() const;
};

/// Equation (3) from the neighbours' latest published formation errors:
///   c_i = gamma * sum_j sat(e_j - e_i),  j over neighbours in Mode::Tracking,
///   sat(d) = d * min(1, max_difference_m / |d|)  (docs/control.md).
Eigen::Vector2d consensus_correction(int self_id, const Eigen::Vector2d& e_self,
                                     const Inbox& inbox, const ConsensusParams& params);

}  // namespace skein::agent
