// The value messages vehicles exchange: the only way one vehicle learns about another.
// The in-memory bus (sim) and the DDS transport carry exactly these; idl/ mirrors them.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace skein {

/// Vehicle ids are 0..kMaxVehicleId (scenario files, the wire's validation).
constexpr int kMaxVehicleId = 9999;

enum class Role : std::uint8_t { Leader = 0, Follower = 1 };

/// What a vehicle is doing with its references.
enum class Mode : std::uint8_t {
  Tracking = 0,       // fresh leader reference (or the leader's own path)
  Extrapolating = 1,  // leader reference stale: flying the last horizon forward
  Hover = 2,          // no usable reference: holding position
};

/// What a vehicle's safety filter did with its command at one step (safety.hpp).
enum class SafetyState : std::uint8_t {
  Off = 0,       // no filter: a neighbour that does not filter gets no share of a constraint
  Idle = 1,      // no barrier binds: the command passes unchanged
  Active = 2,    // the command was changed to keep every barrier
  Fallback = 3,  // infeasible: the least-violating command was flown
};

const char* to_string(Role r);
const char* to_string(Mode m);
const char* to_string(SafetyState s);

struct VehicleStateMsg {
  std::int32_t vehicle_id = 0;
  std::int64_t step = 0;       // control step index k
  double t_s = 0.0;            // simulated time k * dt
  std::uint32_t sequence = 0;  // per-writer sample counter
  Role role = Role::Follower;
  Mode mode = Mode::Tracking;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();       // m
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();       // m/s
  Eigen::Vector3d euler_rad = Eigen::Vector3d::Zero();  // roll, pitch, yaw
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();       // rad/s
  double thrust_N = 0.0;
  Eigen::Vector3d attitude_cmd_rad = Eigen::Vector3d::Zero();  // roll, pitch, yaw commands
  double accel_z_cmd_mps2 = 0.0;
  Eigen::Vector3d formation_error_m = Eigen::Vector3d::Zero();  // p - p_des (followers)
  bool has_slot = false;  // formation_error_m is measured against a slot (the leader: always)
  std::uint32_t term = 0;      // the leadership term this vehicle follows (or leads)
  std::int32_t slot_id = -1;   // followers: whose pattern slot they fly (-1: their own)
  // The election's pre-vote (leadership.hpp): this vehicle has not heard the leader of its
  // view within its liveness bound. A takeover needs a majority of the swarm saying so.
  bool leader_lost = false;
  // Followers: the margin measured on the link of its reference (link.hpp), s.
  double link_latency_s = 0.0;
  // Real time: the process's control deadlines missed so far and the worst lateness (set by
  // skein-agent; 0 in skein sim and lockstep).
  std::uint32_t missed_deadlines = 0;
  double max_lateness_ms = 0.0;
  std::int32_t avoiding_id = -1;                                 // the threat avoided, -1 none
  Eigen::Vector2d avoid_accel_mps2 = Eigen::Vector2d::Zero();    // avoidance command, world x, y
  Eigen::Vector2d consensus_m = Eigen::Vector2d::Zero();         // followers: the consensus term added to the reference, world x, y
  SafetyState safety = SafetyState::Off;                         // what its safety filter did (safety.hpp)
  bool safety_beyond = false;  // it judged a neighbour by a bound older than the bound holds: outside its guarantee
  Eigen::Vector3d safety_accel_mps2 = Eigen::Vector3d::Zero();   // the filter's change of the commanded acceleration, world
  double safety_stalest_s = 0.0;  // the stalest neighbour it judged
  // The plan it holds (plan_tube.hpp): its distance from its slot stays within
  // plan_tube_m + plan_tube_rate_mps * age for a receiver of this sample; 0: no plan to rely on.
  double plan_tube_m = 0.0;
  double plan_tube_rate_mps = 0.0;
  // Its motion promise (motion_promise.hpp): its velocity stays within
  // promise_dv_mps + promise_dv_rate_mps2 * age of this sample's v_W; 0: no promise.
  double promise_dv_mps = 0.0;
  double promise_dv_rate_mps2 = 0.0;
  // Derived where the message is made (publish_state, from_wire), never on the wire: the
  // world tilt of the thrust at euler_rad (attitude.hpp thrust_tilt), which every
  // neighbour's safety filter needs; made once for all of them.
  Eigen::Vector2d thrust_tilt = Eigen::Vector2d::Zero();
  // The simulation's ground truth, for the monitor and the metrics only: no controller
  // reads these (p_W and v_W above are what the vehicle believes).
  Eigen::Vector3d truth_p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d truth_v_W = Eigen::Vector3d::Zero();
};

/// Every number of the state is finite (a diverged flight is not).
bool all_finite(const VehicleStateMsg& m);

/// The state as a compact one carries it (dds.compact_states, idl CompactVehicleState):
/// every real but t_s rounded to the nearest float. The vehicle rounds what it publishes,
/// so every transport delivers the same values; derived fields (thrust_tilt) are the
/// caller's to make again.
void round_to_single(VehicleStateMsg* m);

/// The leader's desired trajectory for one follower over the horizon.
struct FormationRefMsg {
  std::int32_t follower_id = 0;
  std::int32_t leader_id = 0;
  std::int64_t issue_step = 0;   // sample j is for step issue_step + j
  double issue_t_s = 0.0;
  double dt_s = 0.0;
  std::uint32_t sequence = 0;
  std::uint32_t term = 0;        // the issuing leader's term: followers accept only the highest
  std::int32_t slot_id = -1;     // whose pattern slot this trajectory is (-1: follower_id's)
  std::vector<Eigen::Vector3d> p_W;  // j = 0..Np
  std::vector<Eigen::Vector3d> v_W;

  /// Sample for step k, extrapolated with the last velocity beyond the horizon and with
  /// the first before it (a receiver whose clock runs behind the leader's holds references
  /// issued at steps it has not reached).
  void sample(std::int64_t k, Eigen::Vector3d* p, Eigen::Vector3d* v) const;
};

/// What one vehicle holds of the others when it takes a control step.
struct Inbox {
  const FormationRefMsg* reference = nullptr;       // this follower's (leader: unused)
  std::vector<const VehicleStateMsg*> states;       // latest of the other vehicles, by id
};

/// What a vehicle listens to (controller.listen_radius_m, docs/scale.md): the states of the
/// vehicles within radius_m of p_W, and those of `ids` (ascending) wherever they are. An
/// infinite radius: every vehicle's. A transport may deliver more; it must not deliver less.
struct Interest {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  double radius_m = std::numeric_limits<double>::infinity();
  std::vector<int> ids;
  bool everyone() const { return !(radius_m < std::numeric_limits<double>::infinity()); }
};

}  // namespace skein
