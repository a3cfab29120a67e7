#include "skein/mission/keys.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace skein {
namespace {

using T = KeyType;

KeySpec range(const std::string& key, T type, const char* interval, double lo, double hi, std::string note = "") {
  KeySpec s;
  s.key = key;
  s.type = type;
  s.lo = lo;
  s.hi = hi;
  s.lo_open = interval[0] == '(';
  s.hi_open = interval[1] == ')';
  s.note = std::move(note);
  return s;
}
KeySpec num(const std::string& k, const char* iv, double lo, double hi, std::string note = "") {
  return range(k, T::Number, iv, lo, hi, std::move(note));
}
KeySpec integer(const std::string& k, const char* iv, double lo, double hi, std::string note = "") {
  return range(k, T::Integer, iv, lo, hi, std::move(note));
}
KeySpec nums(const std::string& k, const char* iv, double lo, double hi, std::string note = "") {
  return range(k, T::Numbers, iv, lo, hi, std::move(note));
}
KeySpec plain(const std::string& k, T type, std::string note = "") {
  KeySpec s;
  s.key = k;
  s.type = type;
  s.note = std::move(note);
  return s;
}

// The member a key sets, as a function of the scenario (a captureless lambda).
#define SKEIN_FIELD(member) [](Scenario& s) -> KeyField { return &s.member; }

KeySpec bind(KeySpec k, KeyField (*field)(Scenario&), double scale = 1.0) {
  k.field = field;
  k.scale = scale;
  return k;
}

constexpr double kDeg = M_PI / 180.0;
constexpr double kMaxFlight_s = 3600.0;
constexpr double kMaxId = kMaxVehicleId;
constexpr double kMaxSeed = 2147483647.0;

std::vector<KeySpec> build() {
  std::vector<KeySpec> t = {
      plain("name", T::String, "required; 1-64 letters, digits, '_', '-', '.'; it names the output folder"),
      plain("description", T::String),
      bind(num("duration_s", "(]", 0, kMaxFlight_s, "required"), SKEIN_FIELD(duration_s)),
      bind(num("timing.control_dt_s", "[]", 0.001, 0.1), SKEIN_FIELD(control_dt_s)),
      bind(num("timing.plant_dt_s", "[]", 0.0001, 0.02, "must divide control_dt_s"), SKEIN_FIELD(plant_dt_s)),
      integer("vehicles[].id", "[]", 0, kMaxId),
      plain("vehicles[].role", T::String, "leader or follower"),
      nums("vehicles[].position_m", "[]", -10000, 10000, "x, y, z (z >= 0: above the ground); followers default to their slot"),
      num("vehicles[].yaw_deg", "[]", -360, 360),
      plain("formation.initial", T::String, "a pattern's name"),
      nums("formation.patterns.*.*", "[]", -1000, 1000, "a follower's slot x, y, z in the formation frame"),
      num("formation.changes[].t_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      plain("formation.changes[].pattern", T::String, "a pattern's name"),
      num("formation.changes[].transition_s", "[]", 0, 600),
      nums("path.waypoints_m", "[]", -100000, 100000, "each [x, y] or [x, y, turn radius in (0, 1000] m]"),
      bind(num("path.cruise_speed_mps", "(]", 0, 30, "and what the vehicle can fly (docs/feasibility.md)"), SKEIN_FIELD(path.cruise_speed_mps)),
      bind(num("path.accel_mps2", "(]", 0, 20), SKEIN_FIELD(path.accel_mps2)),
      bind(num("path.start_s", "[]", 0, kMaxFlight_s, "at or after duration_s: the swarm hovers throughout"), SKEIN_FIELD(path.start_s)),
      bind(num("path.turn_radius_m", "(]", 0, 1000), SKEIN_FIELD(path.default_turn_radius_m)),
      bind(num("altitude.initial_m", "[]", 0, 1000), SKEIN_FIELD(altitude.initial_m)),
      bind(num("altitude.accel_mps2", "(]", 0, 20), SKEIN_FIELD(altitude.accel_mps2)),
      bind(num("altitude.start_s", "[]", 0, kMaxFlight_s), SKEIN_FIELD(altitude.start_s)),
      num("altitude.segments[].hold_s", "[]", 0, kMaxFlight_s),
      num("altitude.segments[].climb_to_m", "[]", 0, 1000),
      num("altitude.segments[].rate_mps", "(]", 0, 20),
      num("events[].t_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      integer("events[].vehicle", "[]", 0, kMaxId, "a vehicle of the scenario"),
      num("events[].duration_s", "(]", 0, kMaxFlight_s),
      nums("events[].force_N", "[]", -50, 50, "world x, y, z"),
      bind(integer("controller.horizon_steps", "[]", 5, 500), SKEIN_FIELD(controller.horizon_steps)),
      bind(integer("controller.control_moves", "[]", 1, 100), SKEIN_FIELD(controller.control_moves)),
      bind(integer("controller.block_steps", "[]", 1, 500), SKEIN_FIELD(controller.block_steps)),
      bind(num("controller.mpc_weight_position", "(]", 0, 1e6), SKEIN_FIELD(controller.mpc_weight_position)),
      bind(num("controller.mpc_weight_velocity", "[]", 0, 1e6), SKEIN_FIELD(controller.mpc_weight_velocity)),
      bind(num("controller.mpc_weight_move", "(]", 0, 1e6), SKEIN_FIELD(controller.mpc_weight_move)),
      bind(num("controller.lqt_weight_altitude", "(]", 0, 1e6), SKEIN_FIELD(controller.lqt_weight_altitude)),
      bind(num("controller.lqt_weight_climb_rate", "[]", 0, 1e6), SKEIN_FIELD(controller.lqt_weight_climb_rate)),
      bind(num("controller.lqt_weight_accel", "(]", 0, 1e6), SKEIN_FIELD(controller.lqt_weight_accel)),
      bind(num("controller.tangent_min_speed_mps", "(]", 0, 10), SKEIN_FIELD(controller.tangent_min_speed_mps)),
      bind(num("controller.reference_timeout_s", "(]", 0, 60), SKEIN_FIELD(controller.reference_timeout_s)),
      bind(num("controller.hover_timeout_s", "(]", 0, 60, "above reference_timeout_s"), SKEIN_FIELD(controller.hover_timeout_s)),
      bind(num("controller.state_timeout_s", "(]", 0, 60), SKEIN_FIELD(controller.state_timeout_s)),
      bind(plain("controller.election", T::Bool), SKEIN_FIELD(controller.election)),
      bind(num("controller.leader_timeout_s", "(]", 0, 60, "above reference_timeout_s"), SKEIN_FIELD(controller.leader_timeout_s)),
      bind(integer("controller.election_witnesses", "[]", 1, kMaxId + 1,
                   "the lowest ids vote in an election; every vehicle in a swarm that small"),
           SKEIN_FIELD(controller.election_witnesses)),
      bind(num("controller.listen_radius_m", "[]", 0, 1000,
               "the vehicles heard besides leader, witnesses and consensus neighbours; 0: all; unset: all up to 50 "
               "vehicles, else the least radius that holds every neighbour judged (docs/scale.md)"),
           SKEIN_FIELD(controller.listen_radius_m)),
      bind(plain("controller.disturbance_feedforward", T::Bool), SKEIN_FIELD(controller.disturbance_feedforward)),
      bind(plain("controller.delay_compensation", T::Bool), SKEIN_FIELD(controller.delay_compensation)),
      plain("controller.formation_heading", T::String, "path or velocity"),
      plain("controller.reference_mode", T::String,
            "per_follower (the study: the leader sends each follower its reference) or trajectory (the leader "
            "sends its trajectory once; each follower makes the same reference itself)"),
      bind(integer("controller.reference_knot_steps", "[]", 1, 50,
                   "a divisor of horizon_steps: references and trajectories travel as knots every this many "
                   "samples, the samples between by cubic Hermite interpolation; 1: every sample (docs/network.md)"),
           SKEIN_FIELD(controller.reference_knot_steps)),
      bind(num("controller.tilt_kp_per_s2", "(]", 0, 10000), SKEIN_FIELD(controller.attitude.tilt_kp_per_s2)),
      bind(num("controller.tilt_kd_per_s", "(]", 0, 1000), SKEIN_FIELD(controller.attitude.tilt_kd_per_s)),
      bind(num("controller.yaw_kp_per_s2", "(]", 0, 10000), SKEIN_FIELD(controller.attitude.yaw_kp_per_s2)),
      bind(num("controller.yaw_kd_per_s", "(]", 0, 1000), SKEIN_FIELD(controller.attitude.yaw_kd_per_s)),
      bind(num("controller.tilt_limit_deg", "()", 0, 60), SKEIN_FIELD(controller.attitude.tilt_limit_rad), kDeg),
      bind(num("controller.consensus.gain", "[]", 0, 5), SKEIN_FIELD(controller.consensus.gain)),
      bind(num("controller.consensus.max_difference_m", "(]", 0, 100), SKEIN_FIELD(controller.consensus.max_difference_m)),
      plain("controller.consensus.graph", T::Section, "all, or follower id: [neighbour follower ids]"),
      bind(integer("controller.consensus.nearest", "[]", 0, 32, "only the k nearest of the graph's neighbours; 0: all"),
           SKEIN_FIELD(controller.consensus.nearest)),
      bind(num("plant.mass_kg", "[]", 0.05, 20), SKEIN_FIELD(vehicle.mass_kg)),
      bind(num("plant.gravity_mps2", "[]", 1, 30), SKEIN_FIELD(vehicle.gravity_mps2)),
      bind(num("plant.arm_length_m", "[]", 0.02, 2), SKEIN_FIELD(vehicle.arm_length_m)),
      bind(num("plant.thrust_coeff_Ns2", "(]", 0, 1e-3), SKEIN_FIELD(vehicle.thrust_coeff_Ns2)),
      bind(num("plant.torque_coeff_Nms2", "(]", 0, 1e-4), SKEIN_FIELD(vehicle.torque_coeff_Nms2)),
      bind(num("plant.rotor_inertia_kgm2", "[]", 0, 1e-2), SKEIN_FIELD(vehicle.rotor_inertia_kgm2)),
      bind(nums("plant.inertia_kgm2", "(]", 0, 10, "body x, y, z"), SKEIN_FIELD(vehicle.inertia_kgm2)),
      bind(nums("plant.linear_drag_kgps", "[]", 0, 10, "body x, y, z"), SKEIN_FIELD(vehicle.linear_drag_kgps)),
      bind(num("plant.rotor_speed_max_radps", "(]", 0, 100000), SKEIN_FIELD(vehicle.rotor_speed_max_radps)),
      bind(num("plant.motor_time_constant_s", "[]", 0, 1), SKEIN_FIELD(vehicle.motor_time_constant_s)),
      bind(plain("plant.rotor_gyroscopic", T::Bool), SKEIN_FIELD(vehicle.rotor_gyroscopic)),
      bind(nums("atmosphere.wind_mps", "[]", -30, 30, "the mean wind's world x, y, z at reference_height_m"), SKEIN_FIELD(atmosphere.wind_W_mps)),
      bind(num("atmosphere.reference_height_m", "(]", 0, 1000), SKEIN_FIELD(atmosphere.reference_height_m)),
      plain("atmosphere.profile", T::String, "uniform, logarithmic or power_law"),
      bind(num("atmosphere.roughness_length_m", "(]", 0, 10), SKEIN_FIELD(atmosphere.roughness_length_m)),
      bind(num("atmosphere.power_exponent", "(]", 0, 1), SKEIN_FIELD(atmosphere.power_exponent)),
      plain("atmosphere.turbulence", T::Section, "none, light, moderate, severe, or a mapping"),
      plain("atmosphere.turbulence.preset", T::String, "none, light, moderate or severe"),
      num("atmosphere.turbulence.wind_at_6m_mps", "(]", 0, 40),
      bind(num("atmosphere.turbulence.height_m", "(]", 0, 1000), SKEIN_FIELD(atmosphere.turbulence.height_m)),
      bind(num("atmosphere.turbulence.advection_speed_mps", "[]", 0, 40), SKEIN_FIELD(atmosphere.turbulence.advection_speed_mps)),
      bind(num("atmosphere.gusts.sigma_mps", "[]", 0, 20), SKEIN_FIELD(atmosphere.gusts.sigma_mps)),
      bind(num("atmosphere.gusts.sigma_vertical_mps", "[]", 0, 20), SKEIN_FIELD(atmosphere.gusts.sigma_vertical_mps)),
      bind(num("atmosphere.gusts.time_constant_s", "(]", 0, 600), SKEIN_FIELD(atmosphere.gusts.time_constant_s)),
      bind(integer("atmosphere.seed", "[]", 0, kMaxSeed), SKEIN_FIELD(atmosphere.seed)),
      bind(num("sensors.gnss.rate_hz", "(]", 0, 100, "at most 1 / timing.control_dt_s"), SKEIN_FIELD(sensors.gnss_rate_hz)),
      bind(num("sensors.gnss.sigma_horizontal_m", "(]", 0, 100), SKEIN_FIELD(sensors.gnss_sigma_horizontal_m)),
      bind(num("sensors.gnss.sigma_vertical_m", "(]", 0, 100), SKEIN_FIELD(sensors.gnss_sigma_vertical_m)),
      bind(num("sensors.gnss.sigma_velocity_mps", "(]", 0, 10), SKEIN_FIELD(sensors.gnss_sigma_velocity_mps)),
      bind(num("sensors.attitude.sigma_deg", "[]", 0, 11.5), SKEIN_FIELD(sensors.attitude_sigma_rad), kDeg),
      bind(num("sensors.attitude.bias_sigma_deg", "[]", 0, 11.5), SKEIN_FIELD(sensors.attitude_bias_sigma_rad), kDeg),
      bind(num("sensors.gyro.sigma_degps", "[]", 0, 57), SKEIN_FIELD(sensors.gyro_sigma_radps), kDeg),
      bind(num("sensors.gyro.bias_sigma_degps", "[]", 0, 57), SKEIN_FIELD(sensors.gyro_bias_sigma_radps), kDeg),
      bind(num("estimator.accel_noise_mps2", "(]", 0, 100), SKEIN_FIELD(estimator.accel_noise_mps2)),
      bind(num("estimator.disturbance_rate_mps3", "(]", 0, 100), SKEIN_FIELD(estimator.disturbance_rate_mps3)),
      bind(num("estimator.disturbance_time_constant_s", "(]", 0, 10000, "at least control_dt_s"), SKEIN_FIELD(estimator.disturbance_time_constant_s)),
      plain("dds.naming", T::String,
            "skein (skein_state_<id>, skein::msg::VehicleState) or ros2 (rt/skein/vehicle_<id>/state, "
            "skein_msgs::msg::dds_::VehicleState_: what ROS 2 tools see; docs/ros2.md)"),
      bind(integer("dds.reference_period_steps", "[]", 1, 50,
                   "a leader sends its references every this many control steps, and in real time also at once "
                   "on a change of term or slots (skein sim and lockstep: the network model's; docs/network.md)"),
           SKEIN_FIELD(reference_period_steps)),
      bind(integer("dds.state_period_steps", "[]", 1, 50,
                   "a vehicle sends its state every this many control steps, and in real time also at once when "
                   "its role, mode, term, pre-vote, slot, safety state or avoided vehicle changes (skein sim and "
                   "lockstep: the network model's; docs/network.md)"),
           SKEIN_FIELD(state_period_steps)),
      bind(integer("dds.max_state_period_steps", "[]", 0, 50,
                   "in real time, the send period follows the channel (doubled on loss, back a step at a time) up "
                   "to this many steps (at least dds.state_period_steps; with the safety filter on, at most "
                   "safety.max_age_s; 0, the default: the period stays fixed; docs/network.md)"),
           SKEIN_FIELD(max_state_period_steps)),
      bind(plain("dds.compact_states", T::Bool,
                 "states in single precision on the wire (CompactVehicleState, 236 B against 404), rounded alike "
                 "by every transport, so sim, lockstep and real time fly the same values (docs/network.md)"),
           SKEIN_FIELD(compact_states)),
      range("network.links[].from[]", T::Integers, "[]", 0, kMaxId, "vehicle ids (default: every vehicle)"),
      range("network.links[].to[]", T::Integers, "[]", 0, kMaxId, "vehicle ids (default: every vehicle)"),
      plain("network.links[].topics", T::Section, "a list of states, references (default: both)"),
      num("network.partitions[].start_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      num("network.partitions[].end_s", "[]", 0, kMaxFlight_s, "after start_s"),
      range("network.partitions[].a[]", T::Integers, "[]", 0, kMaxId, "vehicle ids"),
      range("network.partitions[].b[]", T::Integers, "[]", 0, kMaxId, "vehicle ids"),
      bind(integer("network.seed", "[]", 0, kMaxSeed), SKEIN_FIELD(network.seed)),
      num("network.rate_kbps", "(]", 0, 1e6,
          "one shared channel of this rate for every sample (skein-netem --rate-kbps; default: unlimited)"),
      num("network.queue_kb", "[]", 2, 1e5, "the channel's tail-drop queue, kB of 1000 B (default 64)"),
      plain("network.delivery", T::String,
            "unicast (a copy per reader, the default) or multicast (once for all: skein run --multicast)"),
      num("faults[].t_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      integer("faults[].lose", "[]", 0, kMaxId, "a vehicle of the scenario"),
      bind(plain("avoidance.enabled", T::Bool), SKEIN_FIELD(avoidance.enabled)),
      bind(num("avoidance.safe_radius_m", "(]", 0, 100), SKEIN_FIELD(avoidance.safe_radius_m)),
      bind(num("avoidance.caution_radius_m", "(]", 0, 1000, "above safe_radius_m"), SKEIN_FIELD(avoidance.caution_radius_m)),
      bind(num("avoidance.gain", "(]", 0, 1000), SKEIN_FIELD(avoidance.gain)),
      bind(num("avoidance.margin", "[]", 1, 10, "times safe_radius_m"), SKEIN_FIELD(avoidance.margin)),
      bind(num("avoidance.return_rate_per_s", "(]", 0, 100), SKEIN_FIELD(avoidance.return_rate_per_s)),
      bind(num("avoidance.tie_angle_deg", "[]", 0, 45), SKEIN_FIELD(avoidance.tie_angle_rad), kDeg),
      bind(num("avoidance.min_time_to_go_s", "(]", 0, 60), SKEIN_FIELD(avoidance.min_time_to_go_s)),
      bind(num("avoidance.consensus_scale", "[]", 0, 1), SKEIN_FIELD(avoidance.consensus_scale)),
      bind(num("avoidance.blind_after_s", "(]", 0, 600), SKEIN_FIELD(avoidance.blind_after_s)),
      bind(plain("safety.enabled", T::Bool), SKEIN_FIELD(safety.enabled)),
      bind(num("safety.radius_m", "(]", 0, 100), SKEIN_FIELD(safety.radius_m)),
      bind(num("safety.buffer_m", "[]", 0, 10), SKEIN_FIELD(safety.buffer_m)),
      bind(num("safety.brake_fraction", "()", 0, 1), SKEIN_FIELD(safety.brake_fraction)),
      bind(num("safety.gamma", "(]", 0, 100), SKEIN_FIELD(safety.gamma)),
      bind(num("safety.max_age_s", "(]", 0, 60), SKEIN_FIELD(safety.max_age_s)),
      bind(num("safety.forget_after_s", "(]", 0, 3600,
               "at least max_age_s; a neighbour silent longer than this is no longer an obstacle (docs/avoidance.md)"),
           SKEIN_FIELD(safety.forget_after_s)),
      bind(num("safety.range_m", "(]", 0, 1000, "above radius_m + buffer_m"), SKEIN_FIELD(safety.range_m)),
      bind(plain("safety.vertical_escape", T::Bool), SKEIN_FIELD(safety.vertical_escape)),
      bind(num("safety.layer_m", "(]", 0, 100), SKEIN_FIELD(safety.layer_m)),
      bind(plain("safety.intent", T::Bool, "rely on the neighbours' published plans: a pair whose slots, less both "
                 "tubes, stay radius_m apart is not constrained (docs/avoidance.md, Plans)"),
           SKEIN_FIELD(safety.intent)),
      bind(num("safety.intent_max_age_s", "(]", 0, 60, "a plan is relied on while its sample is at most this old"),
           SKEIN_FIELD(safety.intent_max_age_s)),
      bind(num("safety.tube_margin_m", "(]", 0, 10, "added to the measured tracking error in a published tube"),
           SKEIN_FIELD(safety.tube_margin_m)),
      bind(num("safety.tube_rate_margin_mps", "[]", 0, 10, "added to the measured rate of that error"),
           SKEIN_FIELD(safety.tube_rate_margin_mps)),
      bind(num("criteria.steady_rms_formation_error_m", "(]", 0, 100), SKEIN_FIELD(criteria.steady_rms_formation_error_m)),
      bind(num("criteria.max_turn_formation_error_m", "(]", 0, 100), SKEIN_FIELD(criteria.max_turn_formation_error_m)),
      bind(num("criteria.max_formation_error_m", "(]", 0, 1000), SKEIN_FIELD(criteria.max_formation_error_m)),
      bind(num("criteria.end_formation_error_m", "(]", 0, 1000, "the worst follower's mean error over the flight's last second"),
           SKEIN_FIELD(criteria.end_formation_error_m)),
      bind(num("criteria.max_level_altitude_error_m", "(]", 0, 100), SKEIN_FIELD(criteria.max_level_altitude_error_m)),
      bind(num("criteria.max_altitude_error_m", "(]", 0, 1000), SKEIN_FIELD(criteria.max_altitude_error_m)),
      bind(num("criteria.rms_altitude_error_m", "(]", 0, 100), SKEIN_FIELD(criteria.rms_altitude_error_m)),
      bind(num("criteria.min_separation_m", "(]", 0, 100, "at most the closest pair's distance at the start"), SKEIN_FIELD(criteria.min_separation_m)),
      bind(num("criteria.max_waypoint_miss_m", "(]", 0, 1000), SKEIN_FIELD(criteria.max_waypoint_miss_m)),
      bind(num("criteria.max_settling_time_s", "(]", 0, kMaxFlight_s, "at most duration_s"), SKEIN_FIELD(criteria.max_settling_time_s)),
      bind(num("criteria.settle_window_s", "(]", 0, 600), SKEIN_FIELD(criteria.settle_window_s)),
      bind(integer("criteria.max_vehicles_lost", "[]", 0, kMaxId, "fewer than the vehicles"), SKEIN_FIELD(criteria.max_vehicles_lost)),
      bind(num("criteria.max_leader_handover_s", "(]", 0, 600), SKEIN_FIELD(criteria.max_leader_handover_s)),
      bind(num("criteria.max_missed_deadline_fraction", "()", 0, 1), SKEIN_FIELD(criteria.max_missed_deadline_fraction)),
      bind(num("criteria.settled_error_m", "(]", 0, 100), SKEIN_FIELD(criteria.settled_error_m)),
  };
  // The impairment keys: the network's defaults and each link rule's overrides.
  for (const std::string p : {"network.", "network.links[]."}) {
    t.push_back(num(p + "delay_ms", "[]", 0, 10000, "one way"));
    t.push_back(num(p + "jitter_ms", "[]", 0, 10000));
    t.push_back(plain(p + "jitter", T::String, "uniform or normal"));
    t.push_back(plain(p + "reorder", T::Bool));
    t.push_back(num(p + "loss", "[]", 0, 1));
    t.push_back(num(p + "duplicate", "[]", 0, 1));
    t.push_back(num(p + "bursty.loss", "[)", 0, 1, "with mean_burst"));
    t.push_back(num(p + "bursty.mean_burst", "[]", 1, 1e6, "samples"));
    t.push_back(num(p + "bursty.p_good_to_bad", "[]", 0, 1));
    t.push_back(num(p + "bursty.p_bad_to_good", "(]", 0, 1));
    t.push_back(num(p + "bursty.loss_good", "[]", 0, 1));
    t.push_back(num(p + "bursty.loss_bad", "[]", 0, 1));
  }
  return t;
}

std::string number_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

const char* type_name(KeyType t) {
  switch (t) {
    case T::Number: return "number";
    case T::Integer: return "integer";
    case T::Bool: return "true/false";
    case T::String: return "string";
    case T::Numbers: return "list of numbers";
    case T::Integers: return "list of integers";
    case T::Section: return "see note";
  }
  return "";
}

}  // namespace

bool KeySpec::ranged() const {
  return type == T::Number || type == T::Integer || type == T::Numbers || type == T::Integers;
}

bool KeySpec::accepts(double v, double unit) const {
  if (!std::isfinite(v)) return false;
  const double a = lo * unit, b = hi * unit;
  return (lo_open ? v > a : v >= a) && (hi_open ? v < b : v <= b);
}

std::string KeySpec::range_text() const {
  if (!ranged()) return "";
  return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + (hi_open ? ")" : "]");
}

const std::vector<KeySpec>& scenario_schema() {
  static const std::vector<KeySpec> t = build();
  return t;
}

std::string schema_key(const std::string& path) {
  std::string out;
  for (size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '[') {
      const size_t close = path.find(']', i);
      out += "[]";
      i = close == std::string::npos ? path.size() : close;
    } else {
      out += path[i];
    }
  }
  return out;
}

const KeySpec* find_key_spec(const std::string& path) {
  static const std::map<std::string, const KeySpec*> index = [] {
    std::map<std::string, const KeySpec*> m;
    for (const KeySpec& s : scenario_schema()) m[s.key] = &s;
    return m;
  }();
  const auto it = index.find(schema_key(path));
  return it == index.end() ? nullptr : it->second;
}

std::string KeySpec::name() const { return key.substr(key.rfind('.') + 1); }

std::string KeySpec::parent() const {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? std::string() : key.substr(0, dot);
}

namespace {

/// A bound member's numbers as stored (one per element of a vector; none for a flag or an
/// unset criterion).
std::vector<double> stored_values(const KeyField& f) {
  struct Visit {
    std::vector<double> operator()(std::monostate) const { return {}; }
    std::vector<double> operator()(const double* v) const { return {*v}; }
    std::vector<double> operator()(const int* v) const { return {static_cast<double>(*v)}; }
    std::vector<double> operator()(const bool*) const { return {}; }
    std::vector<double> operator()(const std::uint64_t* v) const { return {static_cast<double>(*v)}; }
    std::vector<double> operator()(const std::optional<double>* v) const {
      return v->has_value() ? std::vector<double>{**v} : std::vector<double>{};
    }
    std::vector<double> operator()(const Eigen::Vector3d* v) const { return {v->x(), v->y(), v->z()}; }
  };
  return std::visit(Visit{}, f);
}

}  // namespace

std::string KeySpec::default_text() const {
  if (!field) return "";
  Scenario sc;
  const KeyField f = field(sc);
  if (const bool* const* b = std::get_if<bool*>(&f)) return **b ? "true" : "false";
  if (const auto* const* o = std::get_if<std::optional<double>*>(&f); o && !(*o)->has_value()) return "not checked";
  const std::vector<double> v = stored_values(f);
  if (v.size() == 1) return number_text(v[0] / scale);
  std::string t = "[";
  for (size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + number_text(v[i] / scale);
  return t + "]";
}

void check_key_ranges(const Scenario& sc) {
  Scenario s = sc;  // the table's accessors take a scenario they could write; this one is a copy
  for (const KeySpec& k : scenario_schema()) {
    if (!k.field || !k.ranged()) continue;
    // Compared in the stored unit, so that a bound written in degrees passes as radians.
    const bool integer = k.type == KeyType::Integer || k.type == KeyType::Integers;
    for (double v : stored_values(k.field(s)))
      if (!k.accepts(v, k.scale) || (integer && v != std::floor(v)))
        throw std::invalid_argument(k.key + ": value " + number_text(v / k.scale) + " outside " + k.range_text() +
                                    (integer ? " (an integer)" : ""));
  }
}

std::string schema_markdown() {
  std::string s = "| key | type | range | default | note |\n|---|---|---|---|---|\n";
  for (const KeySpec& k : scenario_schema()) {
    const std::string d = k.default_text();
    s += "| `" + k.key + "` | " + type_name(k.type) + " | " + (k.ranged() ? "`" + k.range_text() + "`" : "") + " | " +
         (d.empty() ? "" : "`" + d + "`") + " | " + k.note + " |\n";
  }
  return s;
}

}  // namespace skein
