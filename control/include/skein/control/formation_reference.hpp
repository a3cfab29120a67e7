// The leader-generated desired trajectories: from the leader's predicted trajectory over the
// horizon, its tangents and the formation schedule, one FormationRefMsg per follower.
//
// For follower i with slot offset o_i(t) = (a along, c cross, h up) at leader sample j with
// tangent t_j (formation.hpp's rule) and n_j = e3 x t_j:
//   p_i,des(j) = p_L(j) + a t_j + c n_j + h e3                                    (1)
//   v_i,des(j) = v_L(j) + psi_dot(j) e3 x (a t_j + c n_j)                         (2)
//   psi_dot(j) = angle(t_{j-1}, t_{j+1}) / (2 dt)   (one-sided at the ends)       (3)
// where angle(a, b) = atan2(a x b, a . b) needs no unwrapping.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "skein/control/formation.hpp"
#include "skein/link/messages.hpp"

namespace skein {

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

/// The O(1) reference mode (controller.reference_mode: trajectory, docs/architecture.md):
/// the leader publishes this once per step instead of one reference per follower, and each
/// follower makes its own reference from it with reference_from(): the inputs of
/// generate_references, carried exactly.
struct LeaderTrajectoryMsg {
  std::int32_t leader_id = 0;
  std::int64_t issue_step = 0;   // sample j is for step issue_step + j
  double issue_t_s = 0.0;
  double dt_s = 0.0;
  std::uint32_t sequence = 0;
  std::uint32_t term = 0;
  std::int32_t rebase_slot = -1;               // the slot the leader flies itself (-1: none)
  std::vector<Eigen::Vector3d> p_W, v_W;       // the leader's trajectory, j = 0..Np
  std::vector<Eigen::Vector2d> tangent_W;      // the formation's tangent per sample
  std::vector<std::pair<int, int>> slots;      // after a takeover: vehicle -> whose slot; empty: its own
};

/// The caller's scratch for generate_references (sized on first use; no allocation after).
struct ReferenceWorkspace {
  std::vector<double> psi_dot;                                  // heading rate per sample
  std::vector<const std::vector<Eigen::Vector3d>*> slots;       // per reference
  std::vector<Eigen::Vector3d> offsets;                         // per reference, this sample
};

/// Fills each follower's reference from the leader's trajectory and its tangents (one per
/// sample): equations (1)-(3). Each ref's slot_id (or follower_id) says whose slot.
/// rebase_slot >= 0: the leader flies that slot itself (a new leader, docs/faults.md), so
/// every offset is taken relative to it, o_i - o_rebase: the pattern keeps its place.
void generate_references(const LeaderTrajectory& leader, const std::vector<Eigen::Vector2d>& tangents,
                         double t0_s, double dt_s, const FormationSchedule& schedule,
                         std::vector<FormationRefMsg>* refs, ReferenceWorkspace* ws, int rebase_slot = -1);
/// Follower `follower`'s reference from a leader's trajectory: exactly the values the leader
/// computes for it in the per-follower mode (generate_references on that one reference).
/// False when the trajectory gives it no slot (it is the leader, or not in the assignment).
bool reference_from(const LeaderTrajectoryMsg& m, int follower, const FormationSchedule& schedule,
                    FormationRefMsg* out, ReferenceWorkspace* ws, LeaderTrajectory* scratch);

/// reference_from with a schedule and scratch of its own: what a follower (or the sim, for
/// each follower) holds to make references from trajectories. No allocation after the first.
class ReferenceMaker {
 public:
  explicit ReferenceMaker(FormationSchedule schedule) : schedule_(std::move(schedule)) {}
  bool make(const LeaderTrajectoryMsg& m, int follower, FormationRefMsg* out) {
    return reference_from(m, follower, schedule_, out, &ws_, &scratch_);
  }

 private:
  FormationSchedule schedule_;
  ReferenceWorkspace ws_;
  LeaderTrajectory scratch_;
};

/// The same with a workspace of its own (allocates: tests and one-off uses).
inline void generate_references(const LeaderTrajectory& leader, const std::vector<Eigen::Vector2d>& tangents,
                                double t0_s, double dt_s, const FormationSchedule& schedule,
                                std::vector<FormationRefMsg>* refs) {
  ReferenceWorkspace ws;
  generate_references(leader, tangents, t0_s, dt_s, schedule, refs, &ws);
}

}  // namespace skein
