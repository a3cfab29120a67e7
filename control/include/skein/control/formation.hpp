// Formation geometry: patterns, their schedule and the tangential frame in which a
// follower's slot is placed (formation_reference.hpp turns them into desired
// trajectories; consensus.hpp corrects them).
//
// Tangential frame at leader sample j: t = unit(v_L,xy) while |v_L,xy| >= v_min and v_L
// does not point against the reference path (dot(v_L, t_path) > 0); otherwise t = t_path,
// the reference path's tangent at that time, which is defined everywhere, so the frame never
// flips. n = e3 x t (left). Follower i with offset o_i = (a_i along, c_i cross, h_i up):
//   p_i,des = p_L + a_i t + c_i n + h_i e3                                        (1)
//   v_i,des = v_L + psi_dot e3 x (a_i t + c_i n)    (psi: heading of t)           (2)
// Pattern changes blend offsets with a smoothstep over transition_s:
//   o(t) = o_old + (3 s^2 - 2 s^3)(o_new - o_old),  s = (t - t_change) / transition_s
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>


namespace skein {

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
  // By follower id (dense: every controller step looks slots up for each neighbour): its slot
  // in each pattern in use, empty for an id without one.
  std::vector<std::vector<Eigen::Vector3d>> slots_;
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

}  // namespace skein
