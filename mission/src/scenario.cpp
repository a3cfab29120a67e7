#include "skein/mission/scenario.hpp"

#include "skein/mission/keys.hpp"
#include "skein/link/wire_bytes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>

namespace skein {
namespace {
void require(bool ok, const std::string& msg) {
  if (!ok) throw std::invalid_argument(msg);
}
}  // namespace

void ControllerParams::validate() const {
  // Each key's own range is the key table's (check_key_ranges); these are the rules across
  // keys, and the algorithms' own domains.
  attitude.validate();
  require(control_moves <= horizon_steps, "controller.control_moves: must be at most horizon_steps");
  require((control_moves - 1) * block_steps < horizon_steps,
          "controller.block_steps: (control_moves - 1) * block_steps must be < horizon_steps");
  consensus.validate();
  require(horizon_steps % reference_knot_steps == 0,
          "controller.reference_knot_steps: must divide horizon_steps (" + std::to_string(horizon_steps) + ")");
  require(hover_timeout_s > reference_timeout_s, "controller.hover_timeout_s: must be > reference_timeout_s");
  require(leader_timeout_s > reference_timeout_s, "controller.leader_timeout_s: must be > reference_timeout_s");
}

std::int64_t Scenario::network_retention_steps() const {
  const double oldest = std::max(controller.hover_timeout_s, controller.state_timeout_s);
  return Network::window_for(network, control_dt_s) + static_cast<std::int64_t>(std::ceil(oldest / control_dt_s)) + 2;
}

Traffic Scenario::traffic(bool model_holds_back) const {
  Traffic t;
  t.state_period_steps = state_period_steps;
  t.reference_period_steps = reference_period_steps;
  t.drop_unsent = model_holds_back;
  std::vector<int> ids;
  for (const VehicleSpec& v : vehicles) ids.push_back(v.id);
  std::sort(ids.begin(), ids.end());
  std::map<int, std::vector<int>> readers;
  for (int j : ids)
    for (int i : state_inputs(j)) readers[i].push_back(j);
  for (int id : ids) t.states.push_back(Traffic::Sender{id, readers[id]});
  t.followers = follower_ids();
  std::sort(t.followers.begin(), t.followers.end());
  t.trajectory = controller.trajectory_references;
  const auto samples = static_cast<std::size_t>(controller.horizon_steps / std::max(1, controller.reference_knot_steps) + 1);
  t.state_bytes = state_cdr_bytes(compact_states) + kDatagramHeaderBytes;
  t.reference_bytes =
      (t.trajectory ? trajectory_cdr_bytes(samples, 0) : reference_cdr_bytes(samples)) + kDatagramHeaderBytes;
  return t;
}

int Scenario::plant_substeps() const {
  return static_cast<int>(std::lround(control_dt_s / plant_dt_s));
}

std::int64_t Scenario::steps() const {
  return static_cast<std::int64_t>(std::floor(duration_s / control_dt_s + 1e-9));
}

int Scenario::leader_id() const {
  for (const VehicleSpec& v : vehicles)
    if (v.role == Role::Leader) return v.id;
  throw std::invalid_argument("vehicles: no leader");
}

std::vector<int> Scenario::follower_ids() const {
  std::vector<int> ids;
  for (const VehicleSpec& v : vehicles)
    if (v.role == Role::Follower) ids.push_back(v.id);
  return ids;
}

bool Scenario::may_lead(int id) const { return spec(id).role == Role::Leader || controller.election; }

bool Scenario::may_follow(int id) const {
  return spec(id).role == Role::Follower || (controller.election && vehicles.size() > 1);
}

namespace {
/// The staleness the filter meets on the model's slowest link, and whether plans carry it.
struct RestCase {
  double stale_s;
  bool plans;
};
RestCase rest_case(const Scenario& sc) {
  const double oldest = sc.network.max_delay_s() + sc.control_dt_s;
  return RestCase{std::min(sc.network.max_delay_s(), sc.safety.max_age_s),
                  sc.safety.intent && oldest <= sc.safety.intent_max_age_s + 1e-9};
}
}  // namespace

double Scenario::filter_rest_spacing_m() const {
  const double D = safety.radius_m + safety.buffer_m;
  const RestCase c = rest_case(*this);
  if (c.plans || c.stale_s <= 0) return D;
  // safety.hpp at rest: delta = d - D - r must cover sigma^2 / 2A, with A = alpha_b (the
  // neighbour may be judged silent).
  const SafetyBounds b = safety_bounds();
  const double alpha = b.accel_mps2, r = 0.5 * alpha * c.stale_s * c.stale_s, sigma = alpha * c.stale_s;
  return D + r + sigma * sigma / (2.0 * b.brake_mps2(safety));
}

std::string Scenario::rest_spacing_why() const {
  const RestCase c = rest_case(*this);
  if (c.plans || c.stale_s <= 0) return "safety.radius_m + safety.buffer_m";
  std::ostringstream m;
  m.precision(3);
  m << "safety.radius_m + safety.buffer_m, and the reach and stopping distance of a neighbour " << c.stale_s
    << " s stale, the network's largest delay, because "
    << (safety.intent ? "links older than safety.intent_max_age_s carry no plans" : "safety.intent is off");
  return m.str();
}

SafetyBounds Scenario::safety_bounds() const {
  // One bound on every axis: the tilt limit's horizontal acceleration, or less where the
  // thrust range (attitude.hpp clamps it to [0.1, 0.95] of its extremes) cannot climb or
  // descend that hard at full tilt.
  const double g = vehicle.gravity_mps2, tilt = controller.attitude.tilt_limit_rad, m = vehicle.mass_kg;
  const double climb = 0.95 * vehicle.max_thrust_N() * std::cos(tilt) / m - g, descend = g - 0.1 * g;
  SafetyBounds b;
  b.accel_mps2 = std::max(0.0, std::min({g * std::tan(tilt), climb, descend}));
  b.lag_s = controller.attitude.tilt_kd_per_s / controller.attitude.tilt_kp_per_s2;  // 2 zeta / omega_n
  b.period_s = control_dt_s;
  return b;
}

double Scenario::derived_listen_radius_m() const {
  // Nothing judged by distance: only the named vehicles are heard.
  const bool near_consensus = controller.consensus.all_to_all && controller.consensus.gain > 0;
  if (!avoidance.enabled && !safety.enabled && !near_consensus) return 0.0;
  double r = 0.0;
  if (avoidance.enabled) r = std::max(r, 2.0 * avoidance.caution_radius_m);
  const double alpha = safety_bounds().accel_mps2;  // the thrust's acceleration bound
  if (safety.enabled) r = std::max(r, safety.range_m + 0.5 * alpha * safety.max_age_s * safety.max_age_s);
  // The bus finds neighbours by where they were at the last step, and a controller judges
  // a sample flown on at its velocity: two vehicles at twice the cruise speed close
  // 4 v dt over the step, and a sample as old as the state timeout is off by at most
  // alpha tau^2 / 2; half a metre more.
  const double tau = controller.state_timeout_s;
  return std::max(10.0, r + 4.0 * path.cruise_speed_mps * control_dt_s + 0.5 * alpha * tau * tau + 0.5);
}

double Scenario::listen_radius_m() const {
  const double inf = std::numeric_limits<double>::infinity();
  if (!controller.listen_radius_m)
    return static_cast<int>(vehicles.size()) <= ControllerParams::kListenToAllUpTo ? inf : derived_listen_radius_m();
  return *controller.listen_radius_m > 0 ? *controller.listen_radius_m : inf;
}

std::vector<int> Scenario::election_witnesses() const {
  std::vector<int> ids;
  for (const VehicleSpec& v : vehicles) ids.push_back(v.id);
  std::sort(ids.begin(), ids.end());
  if (static_cast<int>(ids.size()) > controller.election_witnesses)
    ids.resize(static_cast<size_t>(controller.election_witnesses));
  return ids;
}

std::vector<int> Scenario::state_inputs(int id) const {
  std::vector<int> out;
  if (avoidance.enabled || safety.enabled || controller.election) {  // every vehicle watches every other one
    for (const VehicleSpec& v : vehicles)
      if (v.id != id) out.push_back(v.id);
    std::sort(out.begin(), out.end());
    return out;
  }
  const ConsensusParams& c = controller.consensus;
  if (spec(id).role != Role::Follower || c.gain == 0.0) return out;
  const auto nb = c.neighbours.find(id);
  for (int f : follower_ids()) {
    if (f == id) continue;
    if (c.all_to_all || (nb != c.neighbours.end() &&
                         std::find(nb->second.begin(), nb->second.end(), f) != nb->second.end()))
      out.push_back(f);
  }
  std::sort(out.begin(), out.end());
  return out;
}

const VehicleSpec& Scenario::spec(int id) const {
  for (const VehicleSpec& v : vehicles)
    if (v.id == id) return v;
  throw std::out_of_range("no vehicle with id " + std::to_string(id));
}

FormationSchedule Scenario::schedule() const {
  return FormationSchedule(patterns, initial_pattern, pattern_changes);
}

double Scenario::derived_turn_radius_m() const {
  // The inner follower's turn radius R - c_max must stay positive with margin, and the
  // outer follower's lateral acceleration v^2 (R + c_max) / R^2 must stay below a_max:
  // R = max(2 c_max, c_max + v^2 / a_max), with a_max = accel_mps2 * 2 (the ramp limit
  // is the along-track acceleration; turns use twice that).
  double c_max = 0.0;
  for (const Pattern& p : patterns)
    for (const auto& [id, o] : p.offsets_m) c_max = std::max(c_max, std::hypot(o.x(), o.y()));
  const double v = path.cruise_speed_mps, a = 2.0 * path.accel_mps2;
  return std::max({2.0 * c_max, c_max + v * v / a, 1.0});
}

void Scenario::validate() const {
  if (const double least = derived_listen_radius_m();
      controller.listen_radius_m && *controller.listen_radius_m > 0 && *controller.listen_radius_m < least) {
    std::ostringstream m;
    m << "controller.listen_radius_m: " << *controller.listen_radius_m << " m is less than the " << least
      << " m within which the controller judges its neighbours (Scenario::derived_listen_radius_m, docs/scale.md): "
         "a vehicle would not hear one it must avoid; leave it out, or 0 for every vehicle";
    throw std::invalid_argument(m.str());
  }
  require(!name.empty(), "name: must not be empty");
  check_key_ranges(*this);  // every member a key sets, inside the key's range (keys.hpp)
  require(plant_dt_s <= control_dt_s, "timing.plant_dt_s: must be at most control_dt_s");
  require(std::abs(plant_substeps() * plant_dt_s - control_dt_s) < 1e-9 * control_dt_s,
          "timing.plant_dt_s: must divide control_dt_s");
  require(!vehicles.empty(), "vehicles: at least one vehicle required");
  std::set<int> ids;
  int leaders = 0;
  for (const VehicleSpec& v : vehicles) {
    require(v.id >= 0 && v.id <= kMaxVehicleId,
            "vehicles: id " + std::to_string(v.id) + " outside [0, " + std::to_string(kMaxVehicleId) + "]");
    require(ids.insert(v.id).second, "vehicles: id " + std::to_string(v.id) + " appears twice");
    require(v.initial_position_m.allFinite() && std::isfinite(v.initial_yaw_rad),
            "vehicles: id " + std::to_string(v.id) + " has a non-finite initial state");
    leaders += v.role == Role::Leader;
  }
  require(leaders == 1, leaders == 0 ? "vehicles: the swarm has no leader"
                                     : "vehicles: more than one leader");
  const std::vector<int> followers = follower_ids();
  require(!patterns.empty() || followers.empty(), "formation.patterns: required with followers");
  for (const Pattern& p : patterns) {
    for (int f : followers)
      require(p.offsets_m.count(f) == 1, "formation.patterns." + p.name + ": no offset for follower " +
                                             std::to_string(f));
    for (const auto& [id, o] : p.offsets_m) {
      require(ids.count(id) && spec(id).role == Role::Follower,
              "formation.patterns." + p.name + ": " + std::to_string(id) + " is not a follower");
      require(o.allFinite(), "formation.patterns." + p.name + ": offset of " + std::to_string(id) +
                                 " is not finite");
      require(o.norm() > 0.5, "formation.patterns." + p.name + ": follower " + std::to_string(id) +
                                  " sits on the leader's slot");
      for (const auto& [id2, o2] : p.offsets_m)  // the message made only for a pair that fails (N^2 pairs)
        if (id2 > id && (o - o2).norm() <= 0.5)
          throw std::invalid_argument("formation.patterns." + p.name + ": followers " + std::to_string(id) + " and " +
                                      std::to_string(id2) + " share a slot");
    }
    // The safety filter holds every pair at rest beyond its rest spacing: slots closer than
    // that could never be flown (the leader's slot is the origin).
    if (!safety.enabled) continue;
    const double D = filter_rest_spacing_m();
    for (const auto& [id, o] : p.offsets_m) {
      auto close = [&](const std::string& what, double d) {
        std::ostringstream m;
        m.precision(3);
        m << "formation.patterns." << p.name << ": " << what << " are " << d << " m apart, inside the "
          << D << " m at which the safety filter holds a pair at rest (" << rest_spacing_why()
          << "), which would hold them apart: spread the pattern or lower safety.radius_m";
        return m.str();
      };
      if (o.norm() <= D)
        throw std::invalid_argument(close("follower " + std::to_string(id) + " and the leader", o.norm()));
      for (const auto& [id2, o2] : p.offsets_m)
        if (id2 > id && (o - o2).norm() <= D)
          throw std::invalid_argument(
              close("followers " + std::to_string(id) + " and " + std::to_string(id2), (o - o2).norm()));
    }
  }
  try {
    (void)schedule();  // unknown pattern names and unordered changes throw here
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("formation: ") + e.what());
  }
  try {
    (void)PathReference(path);
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    throw std::invalid_argument(m.rfind("path", 0) == 0 ? m : "path: " + m);
  }
  for (const AltitudeSegment& s : altitude.segments)
    require(s.hold ? s.hold_s >= 0 : s.rate_mps > 0 && std::isfinite(s.target_m),
            "altitude.segments: a climb needs a finite target and a rate > 0, a hold hold_s >= 0");
  // Times inside the flight.
  const auto inside = [&](double t) { return std::isfinite(t) && t >= 0 && t < duration_s; };
  // (path.start_s and altitude.start_s may lie beyond the end: the swarm then hovers.)
  for (const PatternChange& c : pattern_changes)
    require(inside(c.t_s), "formation.changes: t_s must be inside the flight, [0, duration_s)");
  for (const ForceEvent& e : force_events) require(inside(e.t_s), "events: t_s must be inside the flight, [0, duration_s)");
  for (const Partition& q : network.partitions)
    require(inside(q.start_s), "network.partitions: start_s must be inside the flight, [0, duration_s)");
  // The consensus graph names followers, and not a follower as its own neighbour.
  for (const auto& [id, nbs] : controller.consensus.neighbours) {
    const std::string key = "controller.consensus.graph." + std::to_string(id);
    require(ids.count(id) && spec(id).role == Role::Follower, key + ": " + std::to_string(id) + " is not a follower");
    for (int j : nbs) {
      require(ids.count(j) && spec(j).role == Role::Follower, key + ": neighbour " + std::to_string(j) + " is not a follower");
      require(j != id, key + ": a follower is not its own neighbour");
    }
  }
  // Criteria that can both pass and fail.
  require(criteria.max_vehicles_lost < static_cast<double>(vehicles.size()),
          "criteria.max_vehicles_lost: must be fewer than the vehicles (losing every one cannot be judged)");
  require(!criteria.max_settling_time_s || *criteria.max_settling_time_s <= duration_s,
          "criteria.max_settling_time_s: must be at most duration_s");
  for (const FaultEvent& f : faults) {
    require(ids.count(f.vehicle), "faults: unknown vehicle " + std::to_string(f.vehicle));
    require(std::isfinite(f.t_s) && f.t_s >= 0 && f.t_s <= duration_s, "faults: t_s must be in [0, duration_s]");
  }
  for (const ForceEvent& e : force_events) {
    require(ids.count(e.vehicle), "events: force on unknown vehicle " + std::to_string(e.vehicle));
    require(e.force_W_N.allFinite() && e.duration_s > 0, "events: force must be finite, duration > 0");
  }
  controller.validate();
  avoidance.validate();
  safety.validate();
  vehicle.validate();
  network.validate(control_dt_s);
  for (size_t i = 0; i < network.links.size(); ++i)
    for (const std::vector<int>* g : {&network.links[i].from, &network.links[i].to})
      for (int id : *g)
        require(ids.count(id), "network.links[" + std::to_string(i) + "]: no vehicle " + std::to_string(id));
  for (size_t i = 0; i < network.partitions.size(); ++i)
    for (const std::vector<int>* g : {&network.partitions[i].a, &network.partitions[i].b})
      for (int id : *g)
        require(ids.count(id), "network.partitions[" + std::to_string(i) + "]: no vehicle " + std::to_string(id));
  atmosphere.validate();
  sensors.validate(control_dt_s);
  if (max_state_period_steps > 0) {
    require(max_state_period_steps >= state_period_steps,
            "dds.max_state_period_steps: must be at least dds.state_period_steps (" + std::to_string(state_period_steps) + ")");
    // Sent less often than a neighbour's filter trusts a sample, a state would be braked
    // against as stale between sends.
    require(!safety.enabled || max_state_period_steps * control_dt_s <= safety.max_age_s + 1e-9,
            "dds.max_state_period_steps: " + std::to_string(max_state_period_steps) + " steps of " +
                std::to_string(control_dt_s) + " s exceed safety.max_age_s (" + std::to_string(safety.max_age_s) +
                " s), beyond which the neighbours' safety filters brake against this vehicle as stale");
  }
  require(estimator.disturbance_time_constant_s >= control_dt_s,
          "estimator.disturbance_time_constant_s: must be at least timing.control_dt_s");
}

}  // namespace skein
