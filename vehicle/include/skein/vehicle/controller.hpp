// The formation controller: the outer loops of one vehicle, in either role, as a const
// description plus a state value and a scratch workspace (Drake's System / Context split,
// TinyMPC's cache / workspace split).
//
//   FormationController   const, built once from its params (FormationControllerParams,
//                         taken from the scenario by value), shareable by every vehicle:
//                         the MPC and LQT gains, the path and altitude references, the
//                         formation schedule, the collision avoider's parameters.
//   ControllerState       a value: everything that carries from one control step to the
//                         next (role, previous model states, MPC command, dodge, hover
//                         point, avoidance latches, sequence numbers). Copy it to snapshot,
//                         assign it to restore, set `role` to change role at a step boundary.
//   ControllerWorkspace   scratch sized once (previews, MPC/LQT workspaces, the leader's
//                         path memo); its contents never carry meaning across steps.
//   ControllerOutput      what one step produces: the attitude command for the airframe,
//                         the state message, and (leading) one reference per follower.
//
// Control step k (t = k dt), from the state x_k the caller gives (measured or estimated):
//   both:      every link's latency is measured (link.hpp); other vehicles' states older
//              than controller.state_timeout_s beyond their link's margin are set aside;
//              collision avoidance against the inbox's states (avoidance.hpp), except pairs
//              that both hold slots far enough apart: min |o_i - o_j| - |e_i| - |e_j| >= R_safe
//              (o the scheduled offsets over the next horizon, 0 for the leader; e the last
//              formation errors, both tracking) cannot be closer than R_safe while they hold
//              them, and are not judged -> tilt offset
//              and the dodge, a reference shift d with d'' = a_avoid - w^2 d - 2 w d'
//              (driven by the avoidance, returned by a critically damped spring; against
//              a threat known from a stale sample, d'' = a_avoid until the encounter ends);
//   leader:    path/altitude preview r(k+1..k+Np) -> horizontal MPC (x, y; mpc.hpp) and
//              vertical LQT (lqt.hpp), both predicting over the horizon -> the predicted
//              trajectory -> one FormationRefMsg per follower (formation_reference.hpp);
//   follower:  the leader's reference for this vehicle, aged by step index less the margin
//              measured on its link (link.hpp): fresh ->
//              tracking, older than reference_timeout_s -> extrapolating (its horizon flown
//              forward), older than hover_timeout_s or none -> hover at the point where it
//              began, and hover too while blind (avoidance on: a vehicle within twice the
//              caution radius, not holding a distant slot, last heard more than
//              avoidance.blind_after_s ago); + consensus shift (consensus.hpp) -> horizontal MPC + vertical LQT;
//   both:      ff = -d_xy / g (the estimated disturbance), tilt = limit(tilt + du + ff) - ff,
//              tilt_out = limit(tilt + ff + a_avoid / g); a_z = LQT - d_z; then the safety
//              filter (safety.hpp) against every vehicle heard, u^ = ((g + a_z) tilt_out, a_z)
//              -> u -> roll, pitch, a_z; what it changed is also the MPC's (no wind-up).
// Leadership (leadership.hpp): before anything else, each step updates who leads from the
// heartbeats heard; a follower that takes over starts leading at this step, with term + 1,
// after assigning every other vehicle a slot (assignment.hpp); a leader that hears a
// stronger one steps down. References of a lower term or another leader are ignored.
// A role change (state.role) takes effect at the next step: a follower that starts leading
// flies the scenario's path and altitude profile from the time it takes over (the path is a
// function of time, so it continues from where the old leader was meant to be) and issues
// references to every other follower of the pattern; its own slot stays empty.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "skein/control/attitude.hpp"
#include "skein/control/avoidance.hpp"
#include "skein/vehicle/estimator.hpp"
#include "skein/control/formation_reference.hpp"
#include "skein/control/leadership.hpp"
#include "skein/link/link_estimate.hpp"
#include "skein/control/lqt.hpp"
#include "skein/link/messages.hpp"
#include "skein/control/mpc.hpp"
#include "skein/control/path.hpp"
#include "skein/control/motion_promise.hpp"
#include "skein/control/plan_tube.hpp"
#include "skein/control/safety.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/plant/quadrotor.hpp"

namespace skein {

/// What a vehicle keeps of another's newest state: the fields its election, blind check,
/// safety filter and slot assignment read, a quarter of the message (a vehicle keeps one
/// for each it listens to, and reads them all at every step).
struct HeardState {
  std::int32_t vehicle_id = 0;
  Role role = Role::Follower;
  bool leader_lost = false;
  bool has_slot = false;
  SafetyState safety = SafetyState::Off;
  std::uint32_t term = 0;
  std::int64_t step = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector2d thrust_tilt = Eigen::Vector2d::Zero();
  double accel_z_cmd_mps2 = 0.0;
  double formation_error_norm_m = 0.0;  // |formation_error_m|
  std::int32_t slot_id = -1;
  Tube tube;                            // the plan it published (plan_tube.hpp)
  Promise promise;                      // the motion it promised (motion_promise.hpp)
  HeardState() = default;
  explicit HeardState(const VehicleStateMsg& m)
      : vehicle_id(m.vehicle_id), role(m.role), leader_lost(m.leader_lost), has_slot(m.has_slot), safety(m.safety),
        term(m.term), step(m.step), p_W(m.p_W), v_W(m.v_W), thrust_tilt(m.thrust_tilt),
        accel_z_cmd_mps2(m.accel_z_cmd_mps2), formation_error_norm_m(m.formation_error_m.norm()), slot_id(m.slot_id),
        tube{m.plan_tube_m, m.plan_tube_rate_mps}, promise{m.promise_dv_mps, m.promise_dv_rate_mps2} {}
};

struct ControllerState {
  int id = 0;
  Role role = Role::Follower;
  double yaw_hold_rad = 0.0;
  bool have_prev = false;                    // xm_prev holds the previous step's model states
  std::array<Eigen::Vector4d, 2> xm_prev{};  // horizontal model [p v tilt tilt'] per axis
  Eigen::Vector2d tilt_cmd = Eigen::Vector2d::Zero();  // the MPC's own command (world tilt)
  Eigen::Vector2d dodge_m = Eigen::Vector2d::Zero();   // reference shift from avoiding, m
  Eigen::Vector2d dodge_mps = Eigen::Vector2d::Zero(); // and its rate, m/s
  bool hovering = false;
  Eigen::Vector3d hover_point_W = Eigen::Vector3d::Zero();
  AvoidanceLatches avoidance;
  SafetyMemory safety;
  PlanTube tube;                       // its commitment to its plan, what it publishes of it
  MotionPromise promise;               // its commitment to its motion, likewise
  bool starts_on_slot = false;         // the scenario starts it on its slot (or it leads)
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();  // where it starts
  double accel_z_cmd_mps2 = 0.0;       // the vertical command of the last step (what it flies now)
  // The newest state heard of every vehicle it listens to (its start before), ascending by
  // id; listening within a radius (docs/scale.md), a vehicle heard beyond it is forgotten.
  std::vector<HeardState> heard;
  std::vector<int> heard_at;           // vehicle id -> its index in `heard` (kNone, kNotHeard)
  static constexpr int kNone = -1;     // no vehicle of the scenario
  static constexpr int kNotHeard = -2; // one of the scenario, not remembered now
  std::vector<int> listen_ids;         // heard wherever they are: leader, witnesses, consensus neighbours
  Eigen::Vector3d listen_at_W = Eigen::Vector3d::Zero();  // where it was at its last step (its start before)
  std::int64_t last_step = -1;       // of its last step
  // What this vehicle measured of each link to it (link.hpp), by the index of `heard`: the
  // vehicle's states, and the references it issued to this one.
  std::vector<LinkEstimate> state_links, ref_links;
  Leadership view;                   // who leads, in which term (leadership.hpp)
  std::int64_t view_since_step = 0;  // the step at which `view` was adopted
  bool leader_lost = false;          // the pre-vote of the last step (leadership.hpp)
  std::vector<std::pair<int, int>> slots;  // leading after a takeover: vehicle -> whose slot it flies
  int slot_version = 0;              // bumped when `slots` changes
  int flown_slot = -1;               // following: the slot of the last reference
  int rebase_slot = -1;              // leading after a takeover: the slot it keeps flying
  Mode mode = Mode::Tracking;        // of the last step
  bool has_slot = false;             // of the last step
  double formation_error_m = 0.0;    // |p - p_des| of the last step (followers)
  std::uint32_t state_sequence = 0;  // of the last state message
  std::uint32_t ref_sequence = 0;    // of the last references
  FormationRefMsg held_ref;          // following: the last reference given (flown when none comes)
  bool has_held_ref = false;

  /// A vehicle of the scenario before its first step.
  static ControllerState initial(const Scenario& sc, int id);
};

enum class LeadershipEvent { None, TookOver, SteppedDown };

struct ControllerOutput {
  AttitudeCommand command;
  LeadershipEvent event = LeadershipEvent::None;  // what this step changed
  AvoidanceCommand avoidance;
  SafetyOutcome safety;
  VehicleStateMsg state;
  std::vector<FormationRefMsg> references;  // leading: one per other follower, else empty
  LeaderTrajectoryMsg trajectory;            // leading: what every reference is made from (valid while leading)
};

/// What the formation controller takes from the scenario, by value, made once
/// (from_scenario): the controller holds these, never the Scenario.
struct FormationControllerParams {
  double control_dt_s = 0.02;
  ControllerParams controller;      // MPC, LQT, attitude, consensus, timeouts, election
  AvoidanceParams avoidance;
  SafetyParams safety;
  SafetyBounds safety_bounds;       // what the airframe allows the safety filter
  plant::QuadrotorParams vehicle;   // the model the MPC and LQT are built on
  PathParams path;
  AltitudeParams altitude;
  FormationSchedule schedule;
  int leader_id = 0;                // the scenario's leader (the first view of who leads)
  std::vector<int> follower_ids;    // the scenario's followers, in the scenario's order
  int vehicle_count = 1;
  double listen_radius_m = std::numeric_limits<double>::infinity();  // Scenario::listen_radius_m
  std::vector<int> witnesses;       // the election's voters, ascending (Scenario::election_witnesses)
  std::vector<bool> votes;          // by vehicle id: a witness
  bool listening() const { return listen_radius_m < std::numeric_limits<double>::infinity(); }

  static FormationControllerParams from_scenario(const Scenario& sc);
};

class FormationController;

struct ControllerWorkspace {
  using Preview = Eigen::Matrix<double, 2, Eigen::Dynamic>;  // rows: position, velocity
  explicit ControllerWorkspace(const FormationController& c);
  Preview refs_x, refs_y, refs_z;  // (2 x Np) per axis: a follower's previews, a dodge's
  Eigen::VectorXd xa, dU;
  Eigen::MatrixXd Xa, dUa, Y;      // leader: both horizontal axes, one per column
  Eigen::MatrixXd z_pred;
  Lqt::Workspace lqt;
  ReferenceWorkspace references;
  LeaderTrajectory traj;           // leader: measured now, then MPC (x, y) and LQT (z)
  std::vector<Eigen::Vector2d> tangents;
  // Leader's path memo: step s in column s mod n and again in s mod n + n, so that any n
  // consecutive steps are contiguous (n = Np + 1). ring_step says which step a slot holds.
  Preview ring_x, ring_y, ring_z;
  std::vector<Eigen::Vector2d> ring_t;
  std::vector<std::int64_t> ring_step;
  int ring_rebase = -1;            // the rebase slot the ring was filled for
  int references_of = -1;          // the leader id output.references are laid out for
  int references_version = -1;     // and its slot_version
  std::vector<Heard> heard;        // election input, built from ControllerState::heard
  std::vector<const VehicleStateMsg*> watched;  // the states the avoider judges this step
  std::vector<SafetyNeighbour> neighbours;       // every vehicle heard, as the safety filter sees it
  SafetySelf self;                               // and the vehicle itself
  Inbox fresh;                     // the inbox without states older than state_timeout_s
  double error_rate_mps = 0.0;     // |v - v_des| of this step (the plan's tube)
  double deviation_mps = 0.0;      // |v - v_ref| of this step, the leader's too (the motion promise)
  double ref_accel_mps2 = 0.0;     // the largest acceleration of the reference flown, over the horizon
  double tube_budget_m = 0.0;      // what the neighbours' slots afford it (plan_tube.hpp)
};

class FormationController {
 public:
  static constexpr double kDodgeOver_m = 1e-3;  // a dodge's shift (m) and rate (m/s) below this: over
  // A threat's sample older than this (s): the dodge's spring lets go until the encounter
  // ends. Measured on the property grid: 200 ms links gain from the spring, 500 ms lose.
  static constexpr double kDodgeSpringMaxAge_s = 0.3;
  explicit FormationController(FormationControllerParams p);
  explicit FormationController(const Scenario& sc)
      : FormationController(FormationControllerParams::from_scenario(sc)) {}

  const FormationControllerParams& params() const { return p_; }
  const IncrementalMpc& horizontal() const { return horizontal_; }  // one world axis
  const SafetyFilter& safety() const { return safety_; }
  const Lqt& vertical() const { return vertical_; }                 // [z vz] <- a_z

  /// Step k from what the vehicle believes of itself (estimator.hpp: the state, estimated
  /// or true; the acceleration disturbance, compensated when
  /// controller.disturbance_feedforward; the last fix's correction) and its inbox.
  void step(std::int64_t k, const Estimate& own, const Inbox& inbox, ControllerState* state,
            ControllerWorkspace* ws, ControllerOutput* out) const;
  /// What the vehicle of `state` listens to at its next step (messages.hpp): everything, or
  /// the vehicles within the listen radius, those it remembers and its listen_ids.
  void interest(const ControllerState& state, Interest* out) const;

 private:
  using PreviewView = Eigen::Map<const ControllerWorkspace::Preview>;
  // The phases of step(), in order.
  /// The links measured, the reference held, the inbox without stale states (returned),
  /// the MPC's memory moved with the fix, what was heard of every vehicle remembered.
  const Inbox& receive(std::int64_t k, const Estimate& own, const Inbox& received, ControllerState* st,
                       ControllerWorkspace* ws) const;
  /// Who leads (leadership.hpp): take over, step down, or neither.
  void update_leadership(std::int64_t k, const Inbox& received, ControllerState* st, ControllerWorkspace* ws,
                         ControllerOutput* out) const;
  /// Line-of-sight avoidance and the dodge (avoidance on); whether the vehicle is blind.
  bool avoid(std::int64_t k, double t, const plant::QuadrotorState& x, const Inbox& inbox, ControllerState* st,
             ControllerWorkspace* ws, ControllerOutput* out) const;
  /// The state message: what the vehicle knows of itself and what this step did.
  void publish_state(std::int64_t k, double t, const plant::QuadrotorState& x, ControllerState* st,
                     const ControllerWorkspace& ws, ControllerOutput* out) const;
  /// The slot a vehicle flies: a follower's slot_id (its own id when -1); the leader's
  /// origin (or, re-based after a takeover, the slot it keeps flying: slot_id).
  struct FlownSlot {
    int id;
    Role role;
    int slot_id;
    static FlownSlot of(const ControllerState& st) {
      return FlownSlot{st.id, st.role, st.role == Role::Leader ? st.rebase_slot : st.flown_slot};
    }
  };
  /// The least distance between two flown slots in the pattern's frame over the
  /// controller's horizon from t, sampled at a tenth of it while a pattern change is due
  /// (one sample when none is).
  double slot_gap_m(const FlownSlot& a, const FlownSlot& b, double t) const;
  void fill_ring(std::int64_t k, int rebase_slot, ControllerWorkspace* ws) const;
  /// The heard memory gains (its start unknown: step -1) or loses vehicle id, in id order.
  static void remember(ControllerState* st, int id);
  static void forget(ControllerState* st, int id);
  static void reindex(ControllerState* st, size_t from);
  /// A takeover: every other vehicle to a slot of the pattern by least total distance.
  void assign_slots(std::int64_t k, ControllerState* st) const;
  /// The margin this vehicle measured on the link from `from` (link.hpp): ages of its
  /// samples are judged beyond it (0 without controller.delay_compensation).
  double tolerance_s(const ControllerState& st, int from, TopicClass c) const;
  void lead(std::int64_t k, const plant::QuadrotorState& x, const Eigen::Vector3d& d, ControllerState* st,
            ControllerWorkspace* ws, ControllerOutput* out) const;
  void follow(std::int64_t k, const plant::QuadrotorState& x, const Eigen::Vector3d& d, const Inbox& inbox,
              bool blind, ControllerState* st, ControllerWorkspace* ws, ControllerOutput* out) const;
  /// The filter's view of this step (ws->self, ws->neighbours) from the heard memory.
  void observe_neighbours(std::int64_t k, const Estimate& own, ControllerState* st, ControllerWorkspace* ws) const;
  /// MPC x, y and LQT z on the previews r(k+1..k+Np) of each axis, then the safety filter.
  void track(const PreviewView& rx, const PreviewView& ry, const PreviewView& rz, bool predict,
             const plant::QuadrotorState& x, const Eigen::Vector3d& d, ControllerState* st,
             ControllerWorkspace* ws, ControllerOutput* out) const;

  const FormationControllerParams p_;
  IncrementalMpc horizontal_;
  Lqt vertical_;
  PathReference path_;
  AltitudeProfile altitude_;
  CollisionAvoider avoider_;
  SafetyFilter safety_;
  /// How far a neighbour may be and still reach the safety filter's range within its
  /// prediction: beyond reach_m + |v_self| lag + |v_j| horizon_s it cannot.
  struct SafetyReach {
    double horizon_s = 0.0, reach_m = 0.0;
    static SafetyReach of(const SafetyParams& p, const SafetyBounds& b, double g);
  };
  const SafetyReach safety_far_;
};

}  // namespace skein
