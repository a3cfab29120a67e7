// Flight metrics computed from the vehicles' state messages alone, independently of what
// the controllers believe: from the true positions the messages carry for the monitor
// (docs/metrics.md), with the estimation error |p^ - p| per vehicle beside them:
//   formation error e_i = p_i - (p_L + R(psi_L) o_i(t)),  psi_L the heading of the leader's
//     reference path's tangent at t (the heading the controllers fly by default:
//     controller.formation_heading), o_i(t) the scheduled (blended) offset;
//   steady window: the reference is straight and level at constant speed (or at rest), with
//     no pattern change or force event, from settle_window_s before until one controller
//     horizon after (the MPC's preview starts manoeuvres early);
//   turn window: within one horizon before, on, or settle_window_s after a corner arc;
//   level window: the altitude reference holds over the same span;
//   altitude error |z_L - z_ref(t)|; minimum pairwise 3-D separation with its pair;
//   waypoint miss: the leader's closest approach to each waypoint's pass point;
//   settling time after the start and after each pattern change: the first time from which
//     max_i |e_i| stays <= settled_error_m for settle_window_s.
// The recorder writes one CSV row per control step (columns in docs/metrics.md).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/link/messages.hpp"
#include "skein/control/path.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/monitor/timeseries.hpp"

namespace skein::monitor {

struct CriterionResult {
  std::string name;
  double value = std::numeric_limits<double>::quiet_NaN();
  double limit = 0.0;
  bool upper = true;  // value must be <= limit (else >= limit)
  bool pass = false;
};

struct FollowerMetrics {
  int id = 0;
  double steady_rms_m = std::numeric_limits<double>::quiet_NaN();
  double turn_max_m = std::numeric_limits<double>::quiet_NaN();
  double max_m = 0.0;
  double rms_m = 0.0;
  double end_m = std::numeric_limits<double>::quiet_NaN();  // mean over its last second judged
};

struct AvoidanceMetrics {
  int id = 0;
  int activations = 0;  // times the vehicle started avoiding
  double time_s = 0.0;  // time spent avoiding
};

/// What one vehicle's safety filter did to its commands (safety.hpp).
struct SafetyMetrics {
  int id = 0;
  double active_s = 0.0;        // time with the command changed (fallbacks included)
  double fallback_s = 0.0;      // time with every barrier not keepable at once
  double mean_change_mps2 = 0.0;  // |u - u^| averaged over the active time
  double max_change_mps2 = 0.0;
  double impulse_mps = 0.0;       // the integral of |u - u^| over the flight: the velocity it changed
  double beyond_age_s = 0.0;      // time judging a neighbour staler than safety.max_age_s
  double max_stalest_s = 0.0;     // the stalest neighbour it judged
  double last_active_t_s = std::numeric_limits<double>::quiet_NaN();  // when it last changed a command
};

/// One real-time process's control timing, as its newest state reported it.
struct Overload {
  int id = 0;
  std::int64_t steps = 0;
  std::int64_t missed_deadlines = 0;
  double missed_fraction = 0.0;
  double max_lateness_ms = 0.0;
};

/// A vehicle not heard at the end of the flight.
struct VehicleLost {
  int id = 0;
  double last_seen_t_s = 0.0;
  bool intended = false;  // killed on purpose by the run (skein run --kill): not counted against max_vehicles_lost
};

/// A vehicle heard again after more than a second of silence (a restarted process).
struct VehicleRejoined {
  int id = 0;
  double t_s = 0.0, gone_since_t_s = 0.0;
};

/// A change of leader seen in the states (leadership.hpp).
struct LeaderChange {
  double t_s = 0.0;  // the new leader's first row
  int from = 0, to = 0;
  std::uint32_t term = 0;
  double handover_s = 0.0;  // from the old leader's last sample
};

/// A split: more than one vehicle leading at once, each heard within kFreshS (a partition
/// in which each side elected its own leader, until the old one steps down).
struct LeadersAtOnce {
  static constexpr double kFreshS = 0.25;  // a leader's sample at most this older than the row's newest
  double t_s = 0.0, until_t_s = 0.0;  // its first and last rows
  std::vector<int> leaders;           // every vehicle that led in it, by id
  double duration_s(double dt_s) const { return until_t_s - t_s + dt_s; }
};

/// How far a vehicle's belief of its position was from the truth, |p^ - p|.
struct EstimationMetrics {
  int id = 0;
  double rms_m = 0.0;
  double max_m = 0.0;
};

struct Summary {
  static constexpr double kAtSlot_m = 0.05;  // a follower ending farther from its slot is reported
  std::string scenario;
  std::uint64_t hash = 0;
  std::int64_t steps = 0;
  double duration_s = 0.0;
  std::vector<FollowerMetrics> followers;
  double steady_rms_formation_error_m = std::numeric_limits<double>::quiet_NaN();  // worst follower
  double max_turn_formation_error_m = std::numeric_limits<double>::quiet_NaN();
  double max_formation_error_m = 0.0;
  double end_formation_error_m = std::numeric_limits<double>::quiet_NaN();  // worst follower's end_m
  double max_level_altitude_error_m = std::numeric_limits<double>::quiet_NaN();
  double max_altitude_error_m = 0.0;
  double rms_altitude_error_m = std::numeric_limits<double>::quiet_NaN();  // over the whole flight
  double min_separation_m = std::numeric_limits<double>::infinity();
  int min_separation_pair[2] = {-1, -1};
  double min_separation_t_s = 0.0;
  double max_waypoint_miss_m = 0.0;
  std::vector<std::pair<double, double>> settling;
  std::vector<AvoidanceMetrics> avoidance;  // per vehicle, by id
  std::vector<SafetyMetrics> safety;        // per vehicle, by id
  bool safety_enabled = false;
  double safety_radius_m = 0.0;
  std::vector<EstimationMetrics> estimation;  // per vehicle, by id
  std::vector<VehicleLost> vehicles_lost;
  std::vector<LeaderChange> leader_changes;
  std::vector<LeadersAtOnce> leaders_at_once;
  double control_dt_s = 0.0;
  std::vector<VehicleRejoined> rejoins;
  std::vector<Overload> overload;  // per vehicle, by id
  double mode_time_s[3] = {0.0, 0.0, 0.0};    // per follower on average: tracking, extrapolating, hover
  double max_estimation_error_m = 0.0;
  bool avoidance_enabled = false;
  double safe_radius_m = 0.0, caution_radius_m = 0.0;  // (event time, settling time; inf: never)
  std::vector<CriterionResult> criteria;
  bool pass = false;
  // What the run came to when it did not fly to its end: "stopped" (a signal or the
  // leader's stop command: judged on the flight so far, never a pass), "refused" (a process
  // was refused by the swarm); empty: "pass" or "fail" by the criteria.
  std::string outcome;
  nlohmann::json link;  // distributed runs: the monitor's message statistics (an object), else null
  nlohmann::json channel;  // the network model's shared channel (model_channel_json), else null
  nlohmann::json run;   // what made the run (program, version, command, mode, speed, host, start), or null

  /// summary.json (docs/metrics.md); a non-finite number is written as null.
  nlohmann::json to_json() const;
  /// One line per criterion, for terminals.
  std::string to_text() const;
};

/// A number as the text outputs print it: 6 significant digits, "null" when not finite.
std::string json_number(double v);
/// A number for nlohmann::json: itself, or null when not finite.
nlohmann::json json_value(double v);

/// What the network model's shared channel (network.rate_kbps) carried over the whole flight,
/// c: its rate, queue and delivery, the datagrams and bytes offered, carried and tail-dropped,
/// the offered kbit/s and the busy fraction.
nlohmann::json channel_json(const skein::Scenario& sc, const skein::ChannelCounts& c);
/// The same from a model of the scenario's own (a process that flies none: the monitor).
/// Null without such a channel.
nlohmann::json model_channel_json(const skein::Scenario& sc);

/// What the swarm's processes sent, from their traffic files (each one process's
/// Outbox::sent as the agent writes it: vehicle, delivery, mission_epoch_ns, written_ns,
/// topics {kind: {samples, datagrams, bytes}}), over wall seconds since the mission's epoch:
/// per vehicle (its processes summed) and per kind, bytes and datagrams per second, and
/// bytes per vehicle-second. Null without a file that counted a second of flight.
nlohmann::json traffic_json(const std::vector<nlohmann::json>& processes);
/// traffic_json of the files in a run folder's traffic/ (a file being written is skipped).
nlohmann::json read_traffic(const std::string& run_folder);
/// traffic_json's figures as one line of summary.txt ("" for null).
std::string traffic_text(const nlohmann::json& traffic);

/// What one recorded row found (for live displays).
struct RowSummary {
  double t_s = 0.0;
  double max_formation_error_m = 0.0;
  double min_separation_m = std::numeric_limits<double>::infinity();
  int pair[2] = {-1, -1};
  double altitude_error_m = std::numeric_limits<double>::quiet_NaN();
};

class FlightRecorder {
 public:
  /// csv may be null (metrics only). Writes the header at once. intended_losses: the vehicles
  /// the run kills on purpose (skein run --kill, never restarted): lost, they are reported as
  /// such and not counted against criteria.max_vehicles_lost, which counts every other loss
  /// (a scenario's own faults: included, its criterion says how many it expects).
  FlightRecorder(const skein::Scenario& sc, std::ostream* csv, std::vector<int> intended_losses = {});
  /// States of every vehicle at step k, any order; a missing vehicle leaves its columns empty.
  RowSummary add(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states);
  Summary finish() const;
  std::int64_t rows() const { return rows_; }
  /// The leader of the rows so far: the vehicle leading the highest term (the scenario's
  /// leader before any row).
  int leader() const { return leader_; }
  /// The followers judged in the last row added: their error and desired point.
  const std::map<int, FollowerCells>& judged() const { return judged_; }

 private:
  const skein::Scenario& sc_;
  std::optional<TimeseriesWriter> writer_;  // none: metrics only
  std::map<int, FollowerCells> judged_;     // the row's followers (scratch)
  skein::PathReference path_;
  skein::AltitudeProfile altitude_;
  skein::FormationSchedule schedule_;
  std::vector<int> ids_, followers_;
  std::vector<int> intended_losses_;
  int leader_;
  std::map<int, std::int64_t> last_seen_, last_seen_before_;
  bool split_ = false;  // the last row had more than one leader (leaders_at_once.back() is open)
  std::map<int, Overload> timing_;  // step each vehicle was last in a row
  std::int64_t recover_until_ = 0;
  static constexpr double kRecoveryS = 15.0;  // after a handover: not steady, not a turn
  Eigen::Vector2d heading_;
  // Prefix counts of unsteady / turning / climbing reference steps, for window queries.
  std::vector<std::int64_t> unsteady_, turning_, climbing_;
  std::int64_t back_steps_ = 0, ahead_steps_ = 0;
  bool window_has(const std::vector<std::int64_t>& prefix, std::int64_t k) const;

  /// One row being judged: its vehicles by id, its leader, the reference and windows.
  struct Row {
    std::int64_t k = 0;
    double t = 0.0;
    std::map<int, const skein::VehicleStateMsg*> by_id;
    const skein::VehicleStateMsg* leader = nullptr;  // leading the highest term
    skein::PathSample reference;
    skein::AltitudeSample altitude;
    bool steady = false, turn_window = false, level = false;
  };
  // The phases of add(), in order.
  Row index_row(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states);  // throws when not finite
  void track_presence(const Row& r);   // last heard, rejoins, deadlines, handovers
  void judge_windows(Row& r);          // steady, turn, level
  void judge_vehicles(const Row& r);   // avoidance, safety filter, estimation
  double judge_followers(const Row& r);  // formation errors; the row's largest
  double judge_altitude(const Row& r);   // the formation origin's; NaN without a leader
  void judge_separation(const Row& r, SwarmCells* cells);  // the closest pair
  std::vector<Eigen::Vector3d> points_;  // judge_separation's scratch: positions by id
  std::vector<int> point_ids_;
  double last_separation_m_ = 1.0;       // its last answer, the grid's first cell
  std::int64_t rows_ = 0;
  std::vector<double> sum2_all_, sum2_steady_, max_all_, max_turn_;
  std::vector<std::int64_t> n_steady_;
  // Each follower's errors over its last second judged: a ring of end_n_ per follower.
  size_t end_n_ = 1;
  std::vector<double> end_ring_;
  std::vector<std::int64_t> end_count_;
  double alt_max_ = 0.0, alt_level_max_ = -1.0, alt_sum2_ = 0.0;
  std::int64_t alt_n_ = 0;
  Summary running_;
  std::vector<double> wp_min_;
  std::vector<std::int64_t> wp_step_;   // the step at which the reference passes each waypoint
  std::int64_t first_judged_ = -1;      // the first row with a vehicle in it
  std::vector<double> t_series_, max_err_series_;
  std::vector<bool> avoiding_;
  std::vector<double> est_sum2_;
  std::vector<std::int64_t> est_n_;
};

}  // namespace skein::monitor
