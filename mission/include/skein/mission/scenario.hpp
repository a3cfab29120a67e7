// A scenario: everything one flight needs, as plain values. Parsed from YAML by
// skein_config (the only place that reads files); validated here.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "skein/control/attitude.hpp"
#include "skein/control/avoidance.hpp"
#include "skein/control/safety.hpp"
#include "skein/control/consensus.hpp"
#include "skein/control/formation.hpp"
#include "skein/link/messages.hpp"
#include "skein/link/network.hpp"
#include "skein/control/path.hpp"
#include "skein/plant/atmosphere.hpp"
#include "skein/plant/quadrotor.hpp"
#include "skein/plant/sensors.hpp"

namespace skein {

struct VehicleSpec {
  int id = 0;
  Role role = Role::Follower;
  Eigen::Vector3d initial_position_m = Eigen::Vector3d::Zero();
  double initial_yaw_rad = 0.0;
};

/// An external force on one vehicle for a while (a gust hitting one follower).
struct ForceEvent {
  double t_s = 0.0;
  double duration_s = 1.0;
  int vehicle = 0;
  Eigen::Vector3d force_W_N = Eigen::Vector3d::Zero();
};

/// A vehicle lost at a flight time (its process killed): it stops, silent, from then on.
/// Flown by `skein sim`; `skein run --kill ID@T` is the same on real processes.
struct FaultEvent {
  double t_s = 0.0;
  int vehicle = 0;
};

struct ControllerParams {
  AttitudeParams attitude;
  int horizon_steps = 100;           // MPC Np and LQT preview (2 s at 50 Hz)
  int control_moves = 10;            // MPC Nc
  int block_steps = 10;              // MPC steps between moves (Nc moves span the horizon)
  double mpc_weight_position = 1.0;  // Q on position error, 1/m^2
  double mpc_weight_velocity = 0.5;  // Q on velocity error, s^2/m^2
  double mpc_weight_move = 5.0;      // R on tilt increments
  double lqt_weight_altitude = 10.0;
  double lqt_weight_climb_rate = 1.0;
  double lqt_weight_accel = 1.0;
  ConsensusParams consensus;
  double tangent_min_speed_mps = 0.2;
  bool disturbance_feedforward = true;  // subtract the estimated disturbance (estimator.hpp)
  // The formation's heading: the leader's reference path tangent (default: sensor noise on
  // the leader's velocity does not rotate the pattern) or, as in the study, its predicted
  // velocity direction (the path tangent below tangent_min_speed_mps).
  bool heading_from_velocity = false;
  bool trajectory_references = false;  // reference_mode: trajectory (formation_reference.hpp)
  // References and trajectories as knots every this many samples (control/knots.hpp): the
  // leader flies and publishes the horizon through its knots; the wire carries the knots.
  int reference_knot_steps = 1;
  // Account for the age of other vehicles' samples: propagate their positions by velocity
  // over the age before avoidance judges them, and judge ages beyond the latency each link
  // is measured to have (link.hpp, docs/network.md). false: take samples as they are.
  bool delay_compensation = true;
  double reference_timeout_s = 0.2;  // older leader reference: extrapolate its horizon
  double hover_timeout_s = 2.0;      // older still (or none): hover in place
  double state_timeout_s = 0.5;      // other vehicles' states older than this are not used
  bool election = true;              // a follower takes the lead when the leader is lost (leadership.hpp)
  double leader_timeout_s = 0.5;     // the leader is lost when not heard for this long
  int election_witnesses = 15;       // the lowest ids that vote in an election (leadership.hpp)
  // What a vehicle listens to (docs/scale.md): the states of the vehicles within this
  // radius, its leader, its consensus neighbours and the election's witnesses. Unset: every
  // vehicle up to kListenToAllUpTo vehicles, else Scenario::derived_listen_radius_m(); 0:
  // every vehicle.
  std::optional<double> listen_radius_m;
  static constexpr int kListenToAllUpTo = 50;
  void validate() const;
};

/// The state estimator's tuning (estimator.hpp, docs/estimation.md).
struct EstimatorParams {
  double accel_noise_mps2 = 0.3;             // sqrt of the model acceleration's PSD, m/s^2/sqrt(Hz)
  double disturbance_rate_mps3 = 0.5;        // sqrt of the disturbance random walk's PSD
  double disturbance_time_constant_s = 0.5;  // sensors off: the disturbance observer's
};

/// Pass criteria; an unset one is not checked. See docs/metrics.md for the windows.
struct Criteria {
  std::optional<double> steady_rms_formation_error_m;
  std::optional<double> max_turn_formation_error_m;
  std::optional<double> max_formation_error_m;
  std::optional<double> end_formation_error_m;  // where the flight ends: did every follower reach its slot
  std::optional<double> max_level_altitude_error_m;
  std::optional<double> max_altitude_error_m;
  std::optional<double> rms_altitude_error_m;
  std::optional<double> min_separation_m;
  std::optional<double> max_waypoint_miss_m;
  std::optional<double> max_settling_time_s;
  double max_vehicles_lost = 0;      // a lost vehicle fails a scenario that does not expect it
  std::optional<double> max_leader_handover_s;   // last sample of the old leader -> first of the new
  std::optional<double> max_missed_deadline_fraction;  // real time: of any process
  double settle_window_s = 5.0;      // after turns, ramps, changes before "steady"
  double settled_error_m = 0.1;      // formation error that counts as settled
};

/// What the author wrote where completion (completion.hpp) would otherwise derive a value.
/// A scenario made in code states everything (the defaults); the loader records the file's.
struct Authored {
  std::vector<bool> position;         // per vehicle (missing entries: written)
  bool altitude_initial = true;       // altitude.initial_m
  bool turbulence_height = true;      // atmosphere.turbulence.height_m
  bool turn_radius = true;            // path.turn_radius_m
  std::vector<double> turn_radius_m;  // the waypoints' radii as written (NaN: derived)
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;                 // file it came from
  std::uint64_t hash = 0;             // FNV-1a of the file's bytes
  double duration_s = 60.0;
  double control_dt_s = 0.02;
  double plant_dt_s = 0.001;
  std::vector<VehicleSpec> vehicles;
  PathParams path;
  AltitudeParams altitude;
  std::vector<Pattern> patterns;
  std::string initial_pattern;
  std::vector<PatternChange> pattern_changes;
  std::vector<ForceEvent> force_events;
  std::vector<FaultEvent> faults;
  ControllerParams controller;
  AvoidanceParams avoidance;
  SafetyParams safety;
  plant::QuadrotorParams vehicle;
  plant::AtmosphereParams atmosphere;
  plant::SensorParams sensors;
  EstimatorParams estimator;
  NetworkParams network;              // impairments between vehicles (network.hpp)
  bool ros2_naming = false;           // dds.naming: ros2 (topics and types as ROS 2 names them)
  int reference_period_steps = 1;     // dds.reference_period_steps: real time, a leader's send period
  int state_period_steps = 1;         // dds.state_period_steps: real time, every vehicle's state send period
  int max_state_period_steps = 0;     // dds.max_state_period_steps: the longest it follows the channel to
                                      // (send_rate.hpp); 0: state_period_steps, fixed
  bool compact_states = false;        // dds.compact_states: states in single precision (CompactVehicleState)
  Criteria criteria;
  Authored authored;

  int plant_substeps() const;
  std::int64_t steps() const;
  int leader_id() const;
  std::vector<int> follower_ids() const;
  const VehicleSpec& spec(int id) const;  // throws std::out_of_range
  /// Whether vehicle id may ever lead, and so publish references and commands: the
  /// scenario's leader, or any vehicle when leadership can change (controller.election).
  bool may_lead(int id) const;
  /// Whether vehicle id may ever follow a reference: a follower, or any vehicle that may
  /// step down under another leader (an election among more than one vehicle).
  bool may_follow(int id) const;
  /// The vehicles whose state messages vehicle id's controller reads (its consensus
  /// neighbours; every other vehicle when collision avoidance is on), ascending. A transport need deliver only these (plus the leader's
  /// reference to a follower).
  std::vector<int> state_inputs(int id) const;
  FormationSchedule schedule() const;
  /// Steps of samples a transport must retain under an impaired network: the longest
  /// delay plus the oldest sample a controller still uses (network.hpp).
  std::int64_t network_retention_steps() const;
  /// What the swarm sends each step, for the network model (network.hpp Traffic): every
  /// vehicle's state and its readers, the references or the trajectory and theirs, their
  /// sizes on the wire (wire_bytes.hpp), at the dds send periods. model_holds_back: the
  /// model holds back what the periods do not send (skein sim, lockstep); false in real
  /// time, whose outbox does it on the wire.
  Traffic traffic(bool model_holds_back) const;
  /// What the swarm's data needs of a shared link in steady flight, kbit/s on the wire
  /// (Traffic::offered_kbit_per_s with one monitor): a narrower channel cannot carry it;
  /// discovery adds to it at start-up.
  double data_kbit_per_s(bool multicast) const { return traffic(true).offered_kbit_per_s(control_dt_s, multicast); }
  /// The radius a vehicle listens within (infinite: every vehicle); see
  /// ControllerParams::listen_radius_m.
  double listen_radius_m() const;
  /// The least radius that holds every vehicle a controller judges by distance (docs/scale.md):
  /// avoidance's blind check at twice the caution radius, the safety filter's range and its
  /// neighbours' reach, plus how far two vehicles can close between samples.
  double derived_listen_radius_m() const;
  /// The vehicles whose votes count in an election (leadership.hpp): the
  /// controller.election_witnesses lowest ids, ascending (every vehicle in a swarm that small).
  std::vector<int> election_witnesses() const;
  /// What the airframe allows the safety filter (safety.hpp).
  SafetyBounds safety_bounds() const;
  /// The distance at which the safety filter holds a pair of vehicles at rest on this
  /// scenario's network (docs/avoidance.md): radius_m + buffer_m where the vehicles' plans
  /// are relied on (safety.intent, links no older than safety.intent_max_age_s), else
  /// also the reach and the stopping distance of a neighbour's staleness at the network
  /// model's largest delay (within safety.max_age_s). rest_spacing_why() says which, in words.
  double filter_rest_spacing_m() const;
  std::string rest_spacing_why() const;
  /// Turn radius that keeps every follower flyable: see docs/control.md.
  double derived_turn_radius_m() const;
  /// Semantic checks; throws std::invalid_argument naming the key.
  void validate() const;
};

}  // namespace skein
