#include "skein/config/schema.hpp"

#include <cmath>
#include <cstdio>
#include <map>

namespace skein::config {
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

constexpr double kMaxFlight_s = 3600.0;
constexpr double kMaxId = 999.0;
constexpr double kMaxSeed = 2147483647.0;

std::vector<KeySpec> build() {
  std::vector<KeySpec> t = {
      plain("name", T::String, "1-64 letters, digits, '_', '-', '.'; it names the output folder"),
      plain("description", T::String),
      num("duration_s", "(]", 0, kMaxFlight_s),
      num("timing.control_dt_s", "[]", 0.001, 0.1),
      num("timing.plant_dt_s", "[]", 0.0001, 0.02, "must divide control_dt_s"),
      integer("vehicles[].id", "[]", 0, kMaxId),
      plain("vehicles[].role", T::String, "leader or follower"),
      nums("vehicles[].position_m", "[]", -10000, 10000, "x, y, z (z >= 0: above the ground); followers default to their slot"),
      num("vehicles[].yaw_deg", "[]", -360, 360),
      plain("formation.initial", T::String, "a pattern's name"),
      nums("formation.patterns.*.*", "[]", -100, 100, "a follower's slot x, y, z in the formation frame"),
      num("formation.changes[].t_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      plain("formation.changes[].pattern", T::String, "a pattern's name"),
      num("formation.changes[].transition_s", "[]", 0, 600),
      nums("path.waypoints_m", "[]", -100000, 100000, "each [x, y] or [x, y, turn radius in (0, 1000] m]"),
      num("path.cruise_speed_mps", "(]", 0, 30, "and what the vehicle can fly (docs/feasibility.md)"),
      num("path.accel_mps2", "(]", 0, 20),
      num("path.start_s", "[]", 0, kMaxFlight_s, "at or after duration_s: the swarm hovers throughout"),
      num("path.turn_radius_m", "(]", 0, 1000),
      num("altitude.initial_m", "[]", 0, 1000),
      num("altitude.accel_mps2", "(]", 0, 20),
      num("altitude.start_s", "[]", 0, kMaxFlight_s),
      num("altitude.segments[].hold_s", "[]", 0, kMaxFlight_s),
      num("altitude.segments[].climb_to_m", "[]", 0, 1000),
      num("altitude.segments[].rate_mps", "(]", 0, 20),
      num("events[].t_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      integer("events[].vehicle", "[]", 0, kMaxId, "a vehicle of the scenario"),
      num("events[].duration_s", "(]", 0, kMaxFlight_s),
      nums("events[].force_N", "[]", -50, 50, "world x, y, z"),
      integer("controller.horizon_steps", "[]", 5, 500),
      integer("controller.control_moves", "[]", 1, 100),
      integer("controller.block_steps", "[]", 1, 500),
      num("controller.mpc_weight_position", "(]", 0, 1e6),
      num("controller.mpc_weight_velocity", "[]", 0, 1e6),
      num("controller.mpc_weight_move", "(]", 0, 1e6),
      num("controller.lqt_weight_altitude", "(]", 0, 1e6),
      num("controller.lqt_weight_climb_rate", "[]", 0, 1e6),
      num("controller.lqt_weight_accel", "(]", 0, 1e6),
      num("controller.tangent_min_speed_mps", "(]", 0, 10),
      num("controller.reference_timeout_s", "(]", 0, 60),
      num("controller.hover_timeout_s", "(]", 0, 60, "above reference_timeout_s"),
      num("controller.state_timeout_s", "(]", 0, 60),
      plain("controller.election", T::Bool),
      num("controller.leader_timeout_s", "(]", 0, 60, "above reference_timeout_s"),
      plain("controller.disturbance_feedforward", T::Bool),
      plain("controller.delay_compensation", T::Bool),
      plain("controller.formation_heading", T::String, "path or velocity"),
      plain("controller.reference_mode", T::String,
            "per_follower (the study: the leader sends each follower its reference) or trajectory (the leader "
            "sends its trajectory once; each follower makes the same reference itself)"),
      num("controller.tilt_kp_per_s2", "(]", 0, 10000),
      num("controller.tilt_kd_per_s", "(]", 0, 1000),
      num("controller.yaw_kp_per_s2", "(]", 0, 10000),
      num("controller.yaw_kd_per_s", "(]", 0, 1000),
      num("controller.tilt_limit_deg", "(]", 0, 60),
      num("controller.consensus.gain", "[]", 0, 10),
      num("controller.consensus.max_difference_m", "(]", 0, 100),
      plain("controller.consensus.graph", T::Section, "all, or follower id: [neighbour follower ids]"),
      num("plant.mass_kg", "[]", 0.05, 20),
      num("plant.gravity_mps2", "[]", 1, 30),
      num("plant.arm_length_m", "[]", 0.02, 2),
      num("plant.thrust_coeff_Ns2", "(]", 0, 1e-3),
      num("plant.torque_coeff_Nms2", "(]", 0, 1e-4),
      num("plant.rotor_inertia_kgm2", "[]", 0, 1e-2),
      nums("plant.inertia_kgm2", "(]", 0, 10, "body x, y, z"),
      nums("plant.linear_drag_kgps", "[]", 0, 10, "body x, y, z"),
      num("plant.rotor_speed_max_radps", "(]", 0, 100000),
      num("plant.motor_time_constant_s", "[]", 0, 1),
      plain("plant.rotor_gyroscopic", T::Bool),
      nums("atmosphere.wind_mps", "[]", -30, 30, "the mean wind's world x, y, z at reference_height_m"),
      num("atmosphere.reference_height_m", "(]", 0, 1000),
      plain("atmosphere.profile", T::String, "uniform, logarithmic or power_law"),
      num("atmosphere.roughness_length_m", "(]", 0, 10),
      num("atmosphere.power_exponent", "(]", 0, 1),
      plain("atmosphere.turbulence", T::Section, "none, light, moderate, severe, or a mapping"),
      plain("atmosphere.turbulence.preset", T::String, "none, light, moderate or severe"),
      num("atmosphere.turbulence.wind_at_6m_mps", "(]", 0, 40),
      num("atmosphere.turbulence.height_m", "(]", 0, 1000),
      num("atmosphere.turbulence.advection_speed_mps", "[]", 0, 40),
      num("atmosphere.gusts.sigma_mps", "[]", 0, 20),
      num("atmosphere.gusts.sigma_vertical_mps", "[]", 0, 20),
      num("atmosphere.gusts.time_constant_s", "(]", 0, 600),
      integer("atmosphere.seed", "[]", 0, kMaxSeed),
      num("sensors.gnss.rate_hz", "(]", 0, 100, "at most the control rate"),
      num("sensors.gnss.sigma_horizontal_m", "[]", 0, 100),
      num("sensors.gnss.sigma_vertical_m", "[]", 0, 100),
      num("sensors.gnss.sigma_velocity_mps", "[]", 0, 10),
      num("sensors.attitude.sigma_deg", "[]", 0, 30),
      num("sensors.attitude.bias_sigma_deg", "[]", 0, 30),
      num("sensors.gyro.sigma_degps", "[]", 0, 100),
      num("sensors.gyro.bias_sigma_degps", "[]", 0, 100),
      num("estimator.accel_noise_mps2", "(]", 0, 100),
      num("estimator.disturbance_rate_mps3", "(]", 0, 100),
      num("estimator.disturbance_time_constant_s", "(]", 0, 10000, "at least control_dt_s"),
      range("network.links[].from[]", T::Integers, "[]", 0, kMaxId, "vehicle ids (default: every vehicle)"),
      range("network.links[].to[]", T::Integers, "[]", 0, kMaxId, "vehicle ids (default: every vehicle)"),
      plain("network.links[].topics", T::Section, "a list of states, references (default: both)"),
      num("network.partitions[].start_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      num("network.partitions[].end_s", "[]", 0, kMaxFlight_s, "after start_s"),
      range("network.partitions[].a[]", T::Integers, "[]", 0, kMaxId, "vehicle ids"),
      range("network.partitions[].b[]", T::Integers, "[]", 0, kMaxId, "vehicle ids"),
      integer("network.seed", "[]", 0, kMaxSeed),
      num("faults[].t_s", "[]", 0, kMaxFlight_s, "inside the flight"),
      integer("faults[].lose", "[]", 0, kMaxId, "a vehicle of the scenario"),
      plain("avoidance.enabled", T::Bool),
      num("avoidance.safe_radius_m", "(]", 0, 100),
      num("avoidance.caution_radius_m", "(]", 0, 1000, "above safe_radius_m"),
      num("avoidance.gain", "[]", 0, 1000),
      num("avoidance.margin", "[]", 0, 10),
      num("avoidance.return_rate_per_s", "(]", 0, 100),
      num("avoidance.tie_angle_deg", "[]", 0, 180),
      num("avoidance.min_time_to_go_s", "[]", 0, 60),
      num("avoidance.consensus_scale", "[]", 0, 1),
      num("avoidance.blind_after_s", "(]", 0, 600),
      plain("safety.enabled", T::Bool),
      num("safety.radius_m", "(]", 0, 100),
      num("safety.buffer_m", "[]", 0, 10),
      num("safety.brake_fraction", "()", 0, 1),
      num("safety.gamma", "(]", 0, 100),
      num("safety.max_age_s", "(]", 0, 60),
      num("safety.range_m", "(]", 0, 1000, "above radius_m + buffer_m"),
      plain("safety.vertical_escape", T::Bool),
      num("safety.layer_m", "(]", 0, 100),
      num("criteria.steady_rms_formation_error_m", "(]", 0, 100),
      num("criteria.max_turn_formation_error_m", "(]", 0, 100),
      num("criteria.max_formation_error_m", "(]", 0, 1000),
      num("criteria.max_level_altitude_error_m", "(]", 0, 100),
      num("criteria.max_altitude_error_m", "(]", 0, 1000),
      num("criteria.rms_altitude_error_m", "(]", 0, 100),
      num("criteria.min_separation_m", "(]", 0, 100, "at most the closest pair's distance at the start"),
      num("criteria.max_waypoint_miss_m", "(]", 0, 1000),
      num("criteria.max_settling_time_s", "(]", 0, kMaxFlight_s, "at most duration_s"),
      num("criteria.settle_window_s", "(]", 0, 600),
      integer("criteria.max_vehicles_lost", "[]", 0, kMaxId, "fewer than the vehicles"),
      num("criteria.max_leader_handover_s", "(]", 0, 600),
      num("criteria.max_missed_deadline_fraction", "()", 0, 1),
      num("criteria.settled_error_m", "(]", 0, 100),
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

bool KeySpec::accepts(double v) const {
  if (!std::isfinite(v)) return false;
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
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

std::string schema_markdown() {
  std::string s = "| key | type | range | note |\n|---|---|---|---|\n";
  for (const KeySpec& k : scenario_schema())
    s += "| `" + k.key + "` | " + type_name(k.type) + " | " + (k.ranged() ? "`" + k.range_text() + "`" : "") + " | " +
         k.note + " |\n";
  return s;
}

}  // namespace skein::config
