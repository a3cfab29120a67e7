#include "skein/monitor/metrics.hpp"

#include "skein/link/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

namespace skein::monitor {
namespace {

}  // namespace

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

nlohmann::json model_channel_json(const skein::Scenario& sc) {
  if (!sc.network.channel.limited()) return nullptr;
  skein::Network net(sc.network, sc.control_dt_s, sc.traffic(true));
  return channel_json(sc, *net.channel_counts(sc.steps()));
}

nlohmann::json channel_json(const skein::Scenario& sc, const skein::ChannelCounts& c) {
  const double flight_s = static_cast<double>(sc.steps() + 1) * sc.control_dt_s;
  const double needed_kbps = sc.data_kbit_per_s(sc.network.multicast);
  return {{"rate_kbps", json_value(sc.network.channel.rate_bps / 1000.0)},
          {"needed_kbit_per_s", json_value(needed_kbps)},
          {"carries_the_swarm", needed_kbps < sc.network.channel.rate_bps / 1000.0},
          {"queue_kb", json_value(sc.network.channel.queue_bytes / 1000.0)},
          {"delivery", sc.network.multicast ? "multicast" : "unicast"},
          {"offered", c.offered},
          {"carried", c.carried},
          {"tail_dropped", c.dropped},
          {"offered_bytes", c.offered_bytes},
          {"carried_bytes", c.carried_bytes},
          {"offered_kbit_per_s", json_value(8e-3 * static_cast<double>(c.offered_bytes) / flight_s)},
          // What the queue still holds at the end leaves after it: the busy fraction is of
          // the flight, at most 1.
          {"utilisation", json_value(std::min(1.0, c.busy_s / flight_s))},
          {"peak_backlog_bytes", c.peak_backlog_bytes}};
}

namespace {
/// One kind's counts in a traffic file (the agent's dds::SendTally).
struct Sent {
  std::int64_t samples = 0, datagrams = 0, bytes = 0;
  Sent& operator+=(const Sent& o) {
    samples += o.samples;
    datagrams += o.datagrams;
    bytes += o.bytes;
    return *this;
  }
};
using SentByKind = std::map<std::string, Sent>;
}  // namespace

nlohmann::json traffic_json(const std::vector<nlohmann::json>& processes) {
  struct Sum {
    double seconds = 0.0;
    nlohmann::json state_period;  // its last process's (the agent's send_rate.hpp)
    SentByKind kinds;
  };
  std::map<int, Sum> vehicles;
  SentByKind kinds;
  std::set<std::string> deliveries;
  double flight_s = 0.0;
  for (const nlohmann::json& p : processes) {
    const double s = 1e-9 * static_cast<double>(p.value("written_ns", std::int64_t{0}) - p.value("mission_epoch_ns", std::int64_t{0}));
    if (p.value("mission_epoch_ns", std::int64_t{0}) <= 0 || !(s > 0.0)) continue;  // never flew
    Sum& v = vehicles[p.value("vehicle", -1)];
    v.seconds += s;
    if (p.contains("state_period")) v.state_period = p["state_period"];
    flight_s = std::max(flight_s, s);
    deliveries.insert(p.value("delivery", "unicast"));
    const nlohmann::json topics = p.value("topics", nlohmann::json::object());
    for (const auto& [kind, t] : topics.items()) {
      const Sent n{t.value("samples", std::int64_t{0}), t.value("datagrams", std::int64_t{0}), t.value("bytes", std::int64_t{0})};
      v.kinds[kind] += n;
      kinds[kind] += n;
    }
  }
  if (!(flight_s >= 1.0)) return nullptr;
  const auto per_s = [](const SentByKind& by_kind, double seconds) {
    nlohmann::json topics = nlohmann::json::object();
    std::int64_t datagrams = 0, bytes = 0;
    for (const auto& [kind, n] : by_kind) {
      topics[kind] = {{"samples", n.samples},
                      {"datagrams", n.datagrams},
                      {"bytes", n.bytes},
                      {"datagrams_per_s", json_value(static_cast<double>(n.datagrams) / seconds)},
                      {"bytes_per_s", json_value(static_cast<double>(n.bytes) / seconds)}};
      datagrams += n.datagrams;
      bytes += n.bytes;
    }
    return nlohmann::json{{"seconds", json_value(seconds)},
                          {"datagrams_per_s", json_value(static_cast<double>(datagrams) / seconds)},
                          {"bytes_per_s", json_value(static_cast<double>(bytes) / seconds)},
                          {"topics", topics}};
  };
  nlohmann::json per_vehicle = nlohmann::json::array();
  double vehicle_seconds = 0.0;
  for (const auto& [id, v] : vehicles) {
    nlohmann::json j = per_s(v.kinds, v.seconds);
    j["id"] = id;
    if (!v.state_period.is_null()) j["state_period"] = v.state_period;
    per_vehicle.push_back(j);
    vehicle_seconds += v.seconds;
  }
  nlohmann::json out = per_s(kinds, flight_s);
  double bytes = 0.0;
  for (const auto& [kind, n] : kinds) bytes += static_cast<double>(n.bytes);
  out["source"] = "the vehicles' writers (traffic/): samples x serialized size + 84 B of headers, one datagram per "
                  "matched reader (unicast) or one (multicast); discovery and retransmissions not counted";
  out["delivery"] = deliveries.size() == 1 ? *deliveries.begin() : "mixed";
  out["bytes_per_vehicle_second"] = json_value(bytes / vehicle_seconds);
  out["vehicles"] = per_vehicle;
  return out;
}

nlohmann::json read_traffic(const std::string& run_folder) {
  std::vector<nlohmann::json> processes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(run_folder) / "traffic", ec)) {
    if (e.path().extension() != ".json") continue;
    std::ifstream f(e.path());
    nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
    if (!j.is_discarded()) processes.push_back(std::move(j));
  }
  return traffic_json(processes);
}

std::string traffic_text(const nlohmann::json& t) {
  if (t.is_null()) return "";
  std::ostringstream o;
  o << "  sent (" << t.value("delivery", "") << "): " << json_number(1e-3 * t.value("bytes_per_vehicle_second", 0.0))
    << " kB per vehicle-second, " << json_number(8e-3 * t.value("bytes_per_s", 0.0)) << " kbit/s in all (";
  bool first = true;
  const nlohmann::json topics = t.value("topics", nlohmann::json::object());
  for (const auto& [kind, k] : topics.items()) {
    o << (first ? "" : ", ") << kind << " " << json_number(8e-3 * k.value("bytes_per_s", 0.0));
    first = false;
  }
  o << "), " << json_number(t.value("datagrams_per_s", 0.0)) << " datagrams/s\n";
  std::string adapted;
  for (const auto& v : t.value("vehicles", nlohmann::json::array()))
    if (v.contains("state_period") && v["state_period"].value("changes", 0) > 0)
      adapted += (adapted.empty() ? "" : ", ") + std::string("vehicle ") + std::to_string(v.value("id", -1)) + " " +
                 json_number(v["state_period"].value("mean_steps", 0.0)) + " steps on average (" +
                 std::to_string(v["state_period"].value("changes", 0)) + " changes)";
  if (!adapted.empty()) o << "  the state send period followed the channel: " << adapted << "\n";
  return o.str();
}

FlightRecorder::FlightRecorder(const skein::Scenario& sc, std::ostream* csv, std::vector<int> intended_losses)
    : sc_(sc),
      path_(sc.path),
      altitude_(sc.altitude),
      schedule_(sc.schedule()),
      followers_(sc.follower_ids()),
      intended_losses_(std::move(intended_losses)),
      leader_(sc.leader_id()) {
  for (const auto& v : sc.vehicles) ids_.push_back(v.id);
  std::sort(ids_.begin(), ids_.end());
  std::sort(followers_.begin(), followers_.end());
  heading_ = path_.at(0.0).tangent_W;
  avoiding_.assign(ids_.size(), false);
  for (int id : ids_) running_.avoidance.push_back(AvoidanceMetrics{id, 0, 0.0});
  for (int id : ids_) running_.estimation.push_back(EstimationMetrics{id, 0.0, 0.0});
  for (int id : ids_) running_.safety.push_back(SafetyMetrics{id});
  est_sum2_.assign(ids_.size(), 0.0);
  est_n_.assign(ids_.size(), 0);
  const size_t nf = followers_.size();
  sum2_all_.assign(nf, 0.0);
  sum2_steady_.assign(nf, 0.0);
  max_all_.assign(nf, 0.0);
  max_turn_.assign(nf, -1.0);
  n_steady_.assign(nf, 0);
  end_n_ = static_cast<size_t>(std::max<long>(1, std::lround(1.0 / sc.control_dt_s)));
  end_ring_.assign(nf * end_n_, 0.0);
  end_count_.assign(nf, 0);
  wp_min_.assign(path_.pass_points().size(), std::numeric_limits<double>::infinity());
  // When the reference passes each waypoint (a restarted monitor judges only those it saw).
  wp_step_.assign(path_.pass_points().size(), 0);
  std::vector<double> wp_best(wp_step_.size(), std::numeric_limits<double>::infinity());
  back_steps_ = static_cast<std::int64_t>(std::lround(sc.criteria.settle_window_s / sc.control_dt_s));
  ahead_steps_ = sc.controller.horizon_steps;
  const std::int64_t n = sc.steps() + ahead_steps_ + 1;
  for (auto* v : {&unsteady_, &turning_, &climbing_}) v->assign(n + 1, 0);
  for (std::int64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * sc.control_dt_s;
    const skein::PathSample ps = path_.at(t);
    const skein::AltitudeSample as = altitude_.at(t);
    for (size_t w = 0; w < wp_best.size() && k <= sc.steps(); ++w) {
      const double d = (ps.p_W - path_.pass_points()[w]).norm();
      if (d < wp_best[w]) {
        wp_best[w] = d;
        wp_step_[w] = k;
      }
    }
    bool forced = false;
    for (const auto& f : sc.force_events) forced |= t >= f.t_s && t < f.t_s + f.duration_s;
    const bool unsteady = ps.in_turn || (ps.moving && !ps.cruising) || !as.holding ||
                          schedule_.changing(t) || forced;
    unsteady_[k + 1] = unsteady_[k] + (unsteady ? 1 : 0);
    turning_[k + 1] = turning_[k] + (ps.in_turn ? 1 : 0);
    climbing_[k + 1] = climbing_[k] + (as.holding ? 0 : 1);
  }
  if (csv) writer_.emplace(csv, ids_, followers_);
}

RowSummary FlightRecorder::add(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states) {
  Row r = index_row(k, states);
  track_presence(r);
  judge_windows(r);
  judge_vehicles(r);
  const double max_err = judge_followers(r);
  t_series_.push_back(r.t);
  max_err_series_.push_back(max_err);
  const double alt_err = judge_altitude(r);
  SwarmCells cells;
  judge_separation(r, &cells);
  if (writer_) {
    cells.path_ref_W_m = r.reference.p_W;
    cells.altitude_ref_m = r.altitude.z_m;
    cells.altitude_error_m = alt_err;
    cells.steady = r.steady;
    cells.turn_window = r.turn_window;
    writer_->row(r.t, r.k, r.by_id, judged_, cells);
  }
  ++rows_;
  return RowSummary{r.t, max_err, cells.min_separation_m, cells.pair[0], cells.pair[1], alt_err};
}

FlightRecorder::Row FlightRecorder::index_row(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states) {
  Row r;
  r.k = k;
  r.t = static_cast<double>(k) * sc_.control_dt_s;
  const double t = r.t;
  for (const auto& s : states) {
    if (!skein::all_finite(s)) {
      char b[200];
      std::snprintf(b, sizeof b, "step %lld (t = %.2f s): vehicle %d's state is not finite: the flight diverged",
                    static_cast<long long>(k), t, s.vehicle_id);
      throw std::runtime_error(b);
    }
    r.by_id[s.vehicle_id] = &s;
  }
  // The leader: the vehicle leading the highest term (the lower id of a tie).
  for (const auto& [id, s] : r.by_id)
    if (s->role == skein::Role::Leader && (!r.leader || s->term > r.leader->term)) r.leader = s;
  r.altitude = altitude_.at(t);
  r.reference = path_.at(t);
  return r;
}

void FlightRecorder::track_presence(const Row& r) {
  // Last heard: the step of the vehicle's own sample (a realtime monitor dead-reckons a late
  // vehicle's row from an older sample, whose step stays).
  if (!r.by_id.empty() && first_judged_ < 0) first_judged_ = r.k;
  const std::int64_t gone = static_cast<std::int64_t>(std::lround(1.0 / sc_.control_dt_s));
  for (const auto& [id, s] : r.by_id) {
    const auto before = last_seen_.find(id);
    if (before != last_seen_.end() && s->step > before->second + gone) {  // back after a silence
      running_.rejoins.push_back(VehicleRejoined{id, r.t, static_cast<double>(before->second) * sc_.control_dt_s});
      recover_until_ = r.k + static_cast<std::int64_t>(std::lround(kRecoveryS / sc_.control_dt_s));
    }
    last_seen_[id] = std::max(last_seen_[id], s->step);
    Overload& o = timing_[id];
    o.id = id;
    o.steps = std::max(o.steps, s->step + 1);
    o.missed_deadlines = std::max<std::int64_t>(o.missed_deadlines, s->missed_deadlines);
    o.max_lateness_ms = std::max(o.max_lateness_ms, s->max_lateness_ms);
  }
  // More than one leader at once, each heard lately (a dead leader's last sample, carried
  // while its successor is elected, is no second leader).
  std::int64_t newest = 0;
  for (const auto& [id, s] : r.by_id) newest = std::max(newest, s->step);
  const auto fresh = static_cast<std::int64_t>(std::lround(LeadersAtOnce::kFreshS / sc_.control_dt_s));
  std::vector<int> leading;
  for (const auto& [id, s] : r.by_id)
    if (s->role == skein::Role::Leader && s->step >= newest - fresh) leading.push_back(id);
  if (leading.size() > 1) {
    if (!split_) running_.leaders_at_once.push_back(LeadersAtOnce{r.t, r.t, {}});
    LeadersAtOnce& l = running_.leaders_at_once.back();
    l.until_t_s = r.t;
    for (int id : leading)
      if (std::find(l.leaders.begin(), l.leaders.end(), id) == l.leaders.end()) l.leaders.push_back(id);
    std::sort(l.leaders.begin(), l.leaders.end());
  }
  split_ = leading.size() > 1;
  if (r.leader && r.leader->vehicle_id != leader_) {
    // A handover: from the old leader's last sample to the new one's first.
    if (leader_ >= 0) {
      const auto seen = last_seen_before_.find(leader_);
      const double from_t = seen == last_seen_before_.end() ? r.t : static_cast<double>(seen->second) * sc_.control_dt_s;
      running_.leader_changes.push_back(LeaderChange{r.t, leader_, r.leader->vehicle_id, r.leader->term, r.t - from_t});
      recover_until_ = r.k + static_cast<std::int64_t>(std::lround(kRecoveryS / sc_.control_dt_s));
    }
    leader_ = r.leader->vehicle_id;
  }
  last_seen_before_ = last_seen_;
}

void FlightRecorder::judge_windows(Row& r) {
  // From the scenario's reference (not from any controller); after a handover the formation
  // is recovering, neither steady nor in a turn, for kRecoveryS.
  const bool recovering = r.k < recover_until_;
  r.steady = r.k >= back_steps_ && !window_has(unsteady_, r.k) && !recovering;
  r.turn_window = window_has(turning_, r.k) && !recovering;
  r.level = r.k >= back_steps_ && !window_has(climbing_, r.k);
  heading_ = r.reference.tangent_W;
}

void FlightRecorder::judge_vehicles(const Row& r) {
  // Avoidance: activations (clear -> avoiding) and time spent avoiding, per vehicle.
  for (size_t i = 0; i < ids_.size(); ++i) {
    const auto it = r.by_id.find(ids_[i]);
    const bool now = it != r.by_id.end() && it->second->avoiding_id >= 0;
    if (now && !avoiding_[i]) ++running_.avoidance[i].activations;
    if (now) running_.avoidance[i].time_s += sc_.control_dt_s;
    if (it != r.by_id.end()) {
      SafetyMetrics& f = running_.safety[i];
      f.max_stalest_s = std::max(f.max_stalest_s, it->second->safety_stalest_s);
      if (it->second->safety_beyond) f.beyond_age_s += sc_.control_dt_s;
    }
    if (it != r.by_id.end() && (it->second->safety == skein::SafetyState::Active ||
                              it->second->safety == skein::SafetyState::Fallback)) {
      SafetyMetrics& f = running_.safety[i];
      const double change = it->second->safety_accel_mps2.norm();
      f.active_s += sc_.control_dt_s;
      f.last_active_t_s = r.t;
      if (it->second->safety == skein::SafetyState::Fallback) f.fallback_s += sc_.control_dt_s;
      f.mean_change_mps2 += change;  // a sum until finish()
      f.impulse_mps += change * sc_.control_dt_s;
      f.max_change_mps2 = std::max(f.max_change_mps2, change);
    }
    if (it != r.by_id.end()) {
      avoiding_[i] = now;
      const double e = (it->second->p_W - it->second->truth_p_W).norm();
      est_sum2_[i] += e * e;
      ++est_n_[i];
      running_.estimation[i].max_m = std::max(running_.estimation[i].max_m, e);
    }
  }
}

double FlightRecorder::judge_followers(const Row& r) {
  double max_err = 0.0;
  judged_.clear();
  for (size_t i = 0; i < followers_.size(); ++i) {
    const int id = followers_[i];
    const auto it = r.by_id.find(id);
    if (!r.leader || it == r.by_id.end() || it->second == r.leader) continue;
    running_.mode_time_s[static_cast<int>(it->second->mode)] += sc_.control_dt_s / static_cast<double>(followers_.size());
    const int slot = it->second->slot_id >= 0 ? it->second->slot_id : id;  // re-assigned after a handover
    // A leader flying a slot of its own (after a takeover): the pattern re-based on it.
    const Eigen::Vector3d base = r.leader->slot_id >= 0 ? schedule_.offset(r.leader->slot_id, r.t) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d des = skein::formation_point(r.leader->truth_p_W, heading_, schedule_.offset(slot, r.t) - base);
    const Eigen::Vector3d e = it->second->truth_p_W - des;
    const double en = e.norm();
    max_err = std::max(max_err, en);
    sum2_all_[i] += en * en;
    max_all_[i] = std::max(max_all_[i], en);
    if (r.steady) {
      sum2_steady_[i] += en * en;
      ++n_steady_[i];
    }
    if (r.turn_window) max_turn_[i] = std::max(max_turn_[i], en);
    end_ring_[i * end_n_ + static_cast<size_t>(end_count_[i]++ % static_cast<std::int64_t>(end_n_))] = en;
    judged_[id] = FollowerCells{e, des};
  }
  return max_err;
}

double FlightRecorder::judge_altitude(const Row& r) {
  double alt_err = std::numeric_limits<double>::quiet_NaN();
  if (r.leader) {
    // The formation's origin: the leader, or the place its slot is taken from after a takeover.
    const Eigen::Vector3d origin = r.leader->slot_id >= 0 ? skein::formation_point(r.leader->truth_p_W, heading_, -schedule_.offset(r.leader->slot_id, r.t))
                                                   : r.leader->truth_p_W;
    alt_err = std::abs(origin.z() - r.altitude.z_m);
    alt_max_ = std::max(alt_max_, alt_err);
    alt_sum2_ += alt_err * alt_err;
    ++alt_n_;
    if (r.level) alt_level_max_ = std::max(alt_level_max_, alt_err);
    const auto& pp = path_.pass_points();
    for (size_t w = 0; w < pp.size(); ++w)
      wp_min_[w] = std::min(wp_min_[w], (origin.head<2>() - pp[w]).norm());
  }
  return alt_err;
}

void FlightRecorder::judge_separation(const Row& r, SwarmCells* cells) {
  // By a grid (neighbours.hpp) sized by the last row's answer: the pair a scan of every
  // pair finds, in O(vehicles).
  points_.clear();
  point_ids_.clear();
  for (const auto& [id, s] : r.by_id) {
    points_.push_back(s->truth_p_W);
    point_ids_.push_back(id);
  }
  const skein::ClosestPair c = skein::closest_pair(points_, 2.0 * last_separation_m_);
  const double min_sep = c.distance_m;
  const int pa = c.a >= 0 ? point_ids_[static_cast<size_t>(c.a)] : -1;
  const int pb = c.b >= 0 ? point_ids_[static_cast<size_t>(c.b)] : -1;
  if (std::isfinite(min_sep)) last_separation_m_ = std::max(min_sep, 0.5);
  if (min_sep < running_.min_separation_m) {
    running_.min_separation_m = min_sep;
    running_.min_separation_pair[0] = pa;
    running_.min_separation_pair[1] = pb;
    running_.min_separation_t_s = r.t;
  }
  cells->min_separation_m = min_sep;
  cells->pair[0] = pa;
  cells->pair[1] = pb;
}

bool FlightRecorder::window_has(const std::vector<std::int64_t>& prefix, std::int64_t k) const {
  const std::int64_t last = static_cast<std::int64_t>(prefix.size()) - 1;
  const std::int64_t a = std::clamp<std::int64_t>(k - back_steps_, 0, last);
  const std::int64_t b = std::clamp<std::int64_t>(k + ahead_steps_ + 1, 0, last);
  return prefix[b] - prefix[a] > 0;
}

Summary FlightRecorder::finish() const {
  Summary s = running_;
  s.scenario = sc_.name;
  s.avoidance_enabled = sc_.avoidance.enabled;
  s.safe_radius_m = sc_.avoidance.safe_radius_m;
  s.caution_radius_m = sc_.avoidance.caution_radius_m;
  s.safety_enabled = sc_.safety.enabled;
  s.safety_radius_m = sc_.safety.radius_m;
  for (SafetyMetrics& f : s.safety)
    f.mean_change_mps2 = f.active_s > 0 ? f.mean_change_mps2 * sc_.control_dt_s / f.active_s : 0.0;
  s.hash = sc_.hash;
  s.steps = rows_;
  s.duration_s = rows_ > 0 ? static_cast<double>(rows_ - 1) * sc_.control_dt_s : 0.0;
  s.control_dt_s = sc_.control_dt_s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double worst_steady = nan, worst_turn = nan;
  for (size_t i = 0; i < followers_.size(); ++i) {
    FollowerMetrics f;
    f.id = followers_[i];
    f.rms_m = rows_ ? std::sqrt(sum2_all_[i] / static_cast<double>(rows_)) : nan;
    f.max_m = max_all_[i];
    if (n_steady_[i] > 0) f.steady_rms_m = std::sqrt(sum2_steady_[i] / static_cast<double>(n_steady_[i]));
    if (max_turn_[i] >= 0) f.turn_max_m = max_turn_[i];
    if (const std::int64_t n = std::min<std::int64_t>(end_count_[i], static_cast<std::int64_t>(end_n_)); n > 0) {
      const auto from = end_ring_.begin() + static_cast<std::ptrdiff_t>(i * end_n_);
      f.end_m = std::accumulate(from, from + n, 0.0) / static_cast<double>(n);
      s.end_formation_error_m = std::isfinite(s.end_formation_error_m) ? std::max(s.end_formation_error_m, f.end_m) : f.end_m;
    }
    if (std::isfinite(f.steady_rms_m)) worst_steady = std::isfinite(worst_steady) ? std::max(worst_steady, f.steady_rms_m) : f.steady_rms_m;
    if (std::isfinite(f.turn_max_m)) worst_turn = std::isfinite(worst_turn) ? std::max(worst_turn, f.turn_max_m) : f.turn_max_m;
    s.max_formation_error_m = std::max(s.max_formation_error_m, f.max_m);
    s.followers.push_back(f);
  }
  s.steady_rms_formation_error_m = worst_steady;
  s.max_turn_formation_error_m = worst_turn;
  s.max_altitude_error_m = alt_max_;
  s.rms_altitude_error_m = alt_n_ ? std::sqrt(alt_sum2_ / static_cast<double>(alt_n_)) : nan;
  s.max_level_altitude_error_m = alt_level_max_ >= 0 ? alt_level_max_ : nan;
  s.max_waypoint_miss_m = 0.0;
  for (size_t w = 0; w < wp_min_.size(); ++w)
    if (wp_step_[w] >= first_judged_) s.max_waypoint_miss_m = std::max(s.max_waypoint_miss_m, wp_min_[w]);
  for (size_t i = 0; i < ids_.size(); ++i) {
    s.estimation[i].rms_m = est_n_[i] ? std::sqrt(est_sum2_[i] / static_cast<double>(est_n_[i])) : nan;
    s.max_estimation_error_m = std::max(s.max_estimation_error_m, s.estimation[i].max_m);
  }

  // Vehicles lost: not heard in the last second of the flight (or never).
  const std::int64_t end = rows_ > 0 ? rows_ - 1 : 0, grace = static_cast<std::int64_t>(std::lround(1.0 / sc_.control_dt_s));
  for (int id : ids_) {
    const auto it = last_seen_.find(id);
    if (it == last_seen_.end() || it->second < end - grace)
      s.vehicles_lost.push_back(
          VehicleLost{id, it == last_seen_.end() ? 0.0 : static_cast<double>(it->second) * sc_.control_dt_s,
                      std::count(intended_losses_.begin(), intended_losses_.end(), id) > 0});
  }
  // Settling after the start, after each pattern change and after each handover.
  const skein::Criteria& c = sc_.criteria;
  std::vector<double> events{0.0};
  for (const auto& ch : sc_.pattern_changes) events.push_back(ch.t_s);
  for (const auto& h : s.leader_changes) events.push_back(h.t_s);
  for (const auto& r : s.rejoins) events.push_back(r.t_s);
  for (double te : events) {
    double settled = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < t_series_.size(); ++i) {
      if (t_series_[i] < te) continue;
      size_t j = i;
      while (j < t_series_.size() && t_series_[j] < t_series_[i] + c.settle_window_s &&
             max_err_series_[j] <= c.settled_error_m)
        ++j;
      // Settled at i only when a whole window from i was recorded below the threshold: a
      // run that ends (or is stopped) before the window is over has not shown it settled.
      if (j < t_series_.size() && t_series_[j] >= t_series_[i] + c.settle_window_s) {
        settled = t_series_[i] - te;
        break;
      }
      i = j;  // the sample at j broke the run; restart after it
    }
    s.settling.emplace_back(te, settled);
  }
  double worst_settle = 0.0;
  for (const auto& [te, ts] : s.settling) worst_settle = std::max(worst_settle, ts);

  auto check = [&](const char* name, const std::optional<double>& limit, double value, bool upper) {
    if (!limit) return;
    CriterionResult r;
    r.name = name;
    r.value = value;
    r.limit = *limit;
    r.upper = upper;
    r.pass = std::isfinite(value) ? (upper ? value <= *limit : value >= *limit) : false;
    s.criteria.push_back(r);
  };
  check("steady_rms_formation_error_m", c.steady_rms_formation_error_m, worst_steady, true);
  check("max_turn_formation_error_m", c.max_turn_formation_error_m, worst_turn, true);
  check("max_formation_error_m", c.max_formation_error_m, s.max_formation_error_m, true);
  check("end_formation_error_m", c.end_formation_error_m, s.end_formation_error_m, true);
  check("max_level_altitude_error_m", c.max_level_altitude_error_m, s.max_level_altitude_error_m, true);
  check("max_altitude_error_m", c.max_altitude_error_m, s.max_altitude_error_m, true);
  check("rms_altitude_error_m", c.rms_altitude_error_m, s.rms_altitude_error_m, true);
  check("min_separation_m", c.min_separation_m, s.min_separation_m, false);
  check("max_waypoint_miss_m", c.max_waypoint_miss_m, s.max_waypoint_miss_m, true);
  check("max_settling_time_s", c.max_settling_time_s, worst_settle, true);
  check("max_vehicles_lost", c.max_vehicles_lost,
        static_cast<double>(std::count_if(s.vehicles_lost.begin(), s.vehicles_lost.end(),
                                          [](const VehicleLost& v) { return !v.intended; })),
        true);
  double worst_missed = 0.0;
  for (auto [id, o] : timing_) {
    o.missed_fraction = o.steps ? static_cast<double>(o.missed_deadlines) / static_cast<double>(o.steps) : 0.0;
    worst_missed = std::max(worst_missed, o.missed_fraction);
    s.overload.push_back(o);
  }
  check("max_missed_deadline_fraction", c.max_missed_deadline_fraction, worst_missed, true);
  double worst_handover = 0.0;
  for (const auto& h : s.leader_changes) worst_handover = std::max(worst_handover, h.handover_s);
  check("max_leader_handover_s", c.max_leader_handover_s, worst_handover, true);
  s.pass = rows_ > 0;
  for (const auto& r : s.criteria) s.pass = s.pass && r.pass;
  return s;
}

nlohmann::json json_value(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Summary::to_json() const {
  using nlohmann::json;
  char hash_hex[24];
  std::snprintf(hash_hex, sizeof hash_hex, "%016llx", static_cast<unsigned long long>(hash));
  json crit = json::array();
  for (const auto& c : criteria)
    crit.push_back({{"name", c.name}, {"value", json_value(c.value)}, {"limit", json_value(c.limit)},
                    {"kind", c.upper ? "max" : "min"}, {"pass", c.pass}});
  json settle = json::array();
  for (const auto& [te, ts] : settling) settle.push_back({{"event_t_s", json_value(te)}, {"settling_time_s", json_value(ts)}});
  json fol = json::array();
  for (const auto& f : followers)
    fol.push_back({{"id", f.id}, {"steady_rms_m", json_value(f.steady_rms_m)}, {"turn_max_m", json_value(f.turn_max_m)},
                   {"max_m", json_value(f.max_m)}, {"rms_m", json_value(f.rms_m)}, {"end_m", json_value(f.end_m)}});
  json av = json::array();
  for (const auto& a : avoidance) av.push_back({{"id", a.id}, {"activations", a.activations}, {"time_s", json_value(a.time_s)}});
  json saf = json::array();
  for (const auto& f : safety)
    saf.push_back({{"id", f.id}, {"active_s", json_value(f.active_s)}, {"fallback_s", json_value(f.fallback_s)},
                   {"mean_change_mps2", json_value(f.mean_change_mps2)}, {"max_change_mps2", json_value(f.max_change_mps2)},
                   {"impulse_mps", json_value(f.impulse_mps)},
                   {"beyond_age_s", json_value(f.beyond_age_s)}, {"max_stalest_s", json_value(f.max_stalest_s)},
                   {"last_active_t_s", json_value(f.last_active_t_s)}});
  json faults = json::array();
  for (const auto& v : vehicles_lost)
    faults.push_back({{"kind", "vehicle_lost"}, {"id", v.id}, {"last_seen_t_s", json_value(v.last_seen_t_s)}, {"intended", v.intended}});
  for (const auto& r : rejoins)
    faults.push_back({{"kind", "vehicle_rejoined"}, {"id", r.id}, {"t_s", json_value(r.t_s)}, {"gone_since_t_s", json_value(r.gone_since_t_s)}});
  for (const auto& h : leader_changes)
    faults.push_back({{"kind", "leader_change"}, {"t_s", json_value(h.t_s)}, {"from", h.from}, {"to", h.to}, {"term", h.term},
                      {"handover_s", json_value(h.handover_s)}});
  double split_s = 0.0;
  for (const auto& l : leaders_at_once) {
    faults.push_back({{"kind", "leaders_at_once"}, {"t_s", json_value(l.t_s)}, {"until_t_s", json_value(l.until_t_s)},
                      {"duration_s", json_value(l.duration_s(control_dt_s))}, {"leaders", l.leaders}});
    split_s += l.duration_s(control_dt_s);
  }
  json over = json::array();
  for (const auto& o : overload)
    over.push_back({{"id", o.id}, {"steps", o.steps}, {"missed_deadlines", o.missed_deadlines},
                    {"missed_fraction", json_value(o.missed_fraction)}, {"max_lateness_ms", json_value(o.max_lateness_ms)}});
  json est = json::array();
  for (const auto& e : estimation) est.push_back({{"id", e.id}, {"rms_m", json_value(e.rms_m)}, {"max_m", json_value(e.max_m)}});
  json out = {
      {"scenario", scenario},
      {"scenario_hash", hash_hex},
      {"steps", steps},
      {"duration_s", json_value(duration_s)},
      {"pass", pass},
      {"outcome", outcome.empty() ? (pass ? "pass" : "fail") : outcome},
      {"criteria", crit},
      {"faults", faults},
      {"metrics",
       {{"steady_rms_formation_error_m", json_value(steady_rms_formation_error_m)},
        {"max_turn_formation_error_m", json_value(max_turn_formation_error_m)},
        {"max_formation_error_m", json_value(max_formation_error_m)},
        {"end_formation_error_m", json_value(end_formation_error_m)},
        {"max_level_altitude_error_m", json_value(max_level_altitude_error_m)},
        {"max_altitude_error_m", json_value(max_altitude_error_m)},
        {"rms_altitude_error_m", json_value(rms_altitude_error_m)},
        {"min_separation_m", json_value(min_separation_m)},
        {"min_separation_pair", {min_separation_pair[0], min_separation_pair[1]}},
        {"leaders_at_once_s", json_value(split_s)},
        {"min_separation_t_s", json_value(min_separation_t_s)},
        {"max_waypoint_miss_m", json_value(max_waypoint_miss_m)},
        {"settling", settle},
        {"max_estimation_error_m", json_value(max_estimation_error_m)},
        {"overload", over},
        {"mode_time_s",
         {{"tracking", json_value(mode_time_s[0])}, {"extrapolating", json_value(mode_time_s[1])}, {"hover", json_value(mode_time_s[2])}}},
        {"estimation", est},
        {"followers", fol},
        {"avoidance",
         {{"enabled", avoidance_enabled},
          {"safe_radius_m", json_value(safe_radius_m)},
          {"caution_radius_m", json_value(caution_radius_m)},
          {"vehicles", av}}},
        {"safety", {{"enabled", safety_enabled}, {"radius_m", json_value(safety_radius_m)}, {"vehicles", saf}}}}}};
  if (!link.is_null()) out["link"] = link;
  if (!channel.is_null()) out["channel"] = channel;
  if (!run.is_null()) out["run"] = run;
  return out;
}

std::string Summary::to_text() const {
  std::ostringstream o;
  std::string label = outcome.empty() ? (pass ? "PASS" : "FAIL") : outcome;
  for (char& c : label) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  o << scenario << ": " << label << " (" << steps << " steps, "
    << json_number(duration_s) << " s)\n";
  for (const auto& c : criteria)
    o << "  " << (c.pass ? "pass " : "FAIL ") << c.name << " = " << json_number(c.value)
      << (c.upper ? " <= " : " >= ") << json_number(c.limit) << "\n";
  for (const auto& v : overload)
    if (v.missed_fraction > 0.01)
      o << "  warning: vehicle " << v.id << "'s process missed " << json_number(100 * v.missed_fraction)
        << " % of its control deadlines (worst " << json_number(v.max_lateness_ms) << " ms late): overloaded\n";
  for (const auto& r : rejoins)
    o << "  vehicle " << r.id << " rejoined at t = " << json_number(r.t_s) << " s (silent since " << json_number(r.gone_since_t_s) << " s)\n";
  if (!channel.is_null())
    o << "  model channel: " << json_number(channel.value("rate_kbps", 0.0)) << " kbit/s " << channel.value("delivery", "")
      << ", offered " << json_number(channel.value("offered_kbit_per_s", 0.0)) << " kbit/s, "
      << std::lround(100.0 * channel.value("utilisation", 0.0)) << " % busy, " << channel.value("tail_dropped", 0)
      << " datagrams tail-dropped\n";
  if (!channel.is_null() && !channel.value("carries_the_swarm", true))
    o << "  the channel cannot carry this swarm: its data needs " << json_number(channel.value("needed_kbit_per_s", 0.0))
      << " kbit/s in steady flight, more than the channel's " << json_number(channel.value("rate_kbps", 0.0))
      << " (a wider channel, longer send periods, compact states or multicast: docs/network.md)\n";
  for (const auto& v : vehicles_lost)
    o << "  vehicle " << v.id << " lost (last heard at t = " << json_number(v.last_seen_t_s) << " s" << (v.intended ? ", killed on purpose" : "")
      << ")\n";
  for (const auto& h : leader_changes)
    o << "  leader " << h.from << " -> " << h.to << " (term " << h.term << ") at t = " << json_number(h.t_s) << " s, handover "
      << json_number(h.handover_s) << " s\n";
  for (const auto& l : leaders_at_once) {
    o << "  leaders";
    for (size_t i = 0; i < l.leaders.size(); ++i) o << (i == 0 ? " " : i + 1 == l.leaders.size() ? " and " : ", ") << l.leaders[i];
    o << " led at once for " << json_number(l.duration_s(control_dt_s)) << " s (t = " << json_number(l.t_s) << " to "
      << json_number(l.until_t_s) << " s): the swarm was split, each side following its own\n";
  }
  for (const auto& a : avoidance)
    if (a.activations > 0)
      o << "  vehicle " << a.id << " avoided " << a.activations << " time(s), " << json_number(a.time_s) << " s in all\n";
  for (const auto& f : safety)
    if (f.active_s > 0)
      o << "  vehicle " << f.id << "'s safety filter changed its command for " << json_number(f.active_s) << " s (mean "
        << json_number(f.mean_change_mps2) << ", max " << json_number(f.max_change_mps2) << " m/s^2, "
        << json_number(f.impulse_mps) << " m/s integrated"
        << (f.fallback_s > 0 ? ", infeasible for " + json_number(f.fallback_s) + " s" : std::string()) << ")\n";
  // What safety left of liveness, said rather than averaged away: a follower that ends away
  // from its slot while its filter still changes its commands is held there (a jam).
  for (const auto& f : followers) {
    const auto sf = std::find_if(safety.begin(), safety.end(), [&](const SafetyMetrics& m) { return m.id == f.id; });
    if (f.end_m > kAtSlot_m && sf != safety.end() && sf->last_active_t_s >= duration_s - 1.0)
      o << "  follower " << f.id << " ends " << json_number(f.end_m)
        << " m from its slot, its safety filter still acting: held apart (docs/avoidance.md, \"Liveness\")\n";
  }
  return o.str();
}

}  // namespace skein::monitor
