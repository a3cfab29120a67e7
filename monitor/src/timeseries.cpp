#include "skein/monitor/timeseries.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <stdexcept>

namespace skein::monitor {

// std::to_chars with a precision is specified as printf in the C locale, without printf's
// cost: formatting was a third of a large swarm's skein sim.
void CellWriter::number(double v) {
  char buf[40];
  buf[0] = ',';
  const auto r = std::to_chars(buf + 1, buf + sizeof buf, v, std::chars_format::general, 10);
  line_.append(buf, static_cast<size_t>(r.ptr - buf));
}

void CellWriter::integer(long long v) { line_ += ',' + std::to_string(v); }

void CellWriter::text(std::string_view v) {
  line_ += ',';
  line_ += v;
}

void CellWriter::empty(int cells) { line_.append(static_cast<size_t>(cells), ','); }

const std::vector<VehicleColumn> kVehicleColumns = {
    {"x_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.truth_p_W.x()); }},
    {"y_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.truth_p_W.y()); }},
    {"z_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.truth_p_W.z()); }},
    {"vx_mps", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.truth_v_W.x()); }},
    {"vy_mps", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.truth_v_W.y()); }},
    {"vz_mps", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.truth_v_W.z()); }},
    {"roll_rad", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.euler_rad(0)); }},
    {"pitch_rad", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.euler_rad(1)); }},
    {"yaw_rad", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.euler_rad(2)); }},
    {"thrust_N", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.thrust_N); }},
    {"roll_cmd_rad", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.attitude_cmd_rad(0)); }},
    {"pitch_cmd_rad", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.attitude_cmd_rad(1)); }},
    {"az_cmd_mps2", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.accel_z_cmd_mps2); }},
    {"mode", [](const VehicleStateMsg& s, CellWriter* w) { w->text(to_string(s.mode)); }},
    {"reported_err_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.formation_error_m.norm()); }},
    {"avoiding_id", [](const VehicleStateMsg& s, CellWriter* w) { w->integer(s.avoiding_id); }},
    {"avoid_ax_mps2", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.avoid_accel_mps2.x()); }},
    {"avoid_ay_mps2", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.avoid_accel_mps2.y()); }},
    {"est_err_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number((s.p_W - s.truth_p_W).norm()); }},
    {"role", [](const VehicleStateMsg& s, CellWriter* w) { w->text(to_string(s.role)); }},
    {"term", [](const VehicleStateMsg& s, CellWriter* w) { w->integer(s.term); }},
    {"consensus_x_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.consensus_m.x()); }},
    {"consensus_y_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.consensus_m.y()); }},
    {"link_latency_s", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.link_latency_s); }},
    {"safety", [](const VehicleStateMsg& s, CellWriter* w) { w->text(to_string(s.safety)); }},
    {"safety_change_mps2", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.safety_accel_mps2.norm()); }},
    {"safety_stalest_s", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.safety_stalest_s); }},
    {"safety_beyond", [](const VehicleStateMsg& s, CellWriter* w) { w->integer(s.safety_beyond ? 1 : 0); }},
    {"plan_tube_m", [](const VehicleStateMsg& s, CellWriter* w) { w->number(s.plan_tube_m); }},
};

const std::vector<const char*> kFollowerColumns = {"err_x_m", "err_y_m", "err_z_m", "err_m",
                                                   "des_x_m", "des_y_m", "des_z_m"};

const std::vector<const char*> kSwarmColumns = {"path_ref_x_m", "path_ref_y_m", "alt_ref_m", "alt_err_m", "min_sep_m",
                                                "min_sep_a",    "min_sep_b",    "steady",    "turn_window"};

namespace {

template <class Names, class Name>
std::string checked(char prefix, int id, const std::string& name, const Names& names, Name name_of) {
  for (const auto& c : names)
    if (name == name_of(c)) return prefix + std::to_string(id) + '_' + name;
  throw std::logic_error(std::string("timeseries.csv has no column ") + prefix + "<id>_" + name);
}

/// The ids of the columns "<prefix><id>_<first>" of a header, in its order.
std::vector<int> ids_with(const std::string& header, char prefix, const std::string& first) {
  std::vector<int> ids;
  size_t start = 0;
  while (start <= header.size()) {
    size_t end = header.find(',', start);
    if (end == std::string::npos) end = header.size();
    const std::string col = header.substr(start, end - start);
    const std::string tail = "_" + first;
    if (col.size() > tail.size() + 1 && col[0] == prefix && col.compare(col.size() - tail.size(), tail.size(), tail) == 0) {
      const std::string digits = col.substr(1, col.size() - tail.size() - 1);
      if (!digits.empty() && std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) ids.push_back(std::stoi(digits));
    }
    start = end + 1;
  }
  return ids;
}

}  // namespace

std::string vehicle_column(int id, const std::string& name) {
  return checked('v', id, name, kVehicleColumns, [](const VehicleColumn& c) { return std::string(c.name); });
}

std::string follower_column(int id, const std::string& name) {
  return checked('f', id, name, kFollowerColumns, [](const char* c) { return std::string(c); });
}

std::vector<int> vehicle_ids(const std::string& header) { return ids_with(header, 'v', kVehicleColumns.front().name); }
std::vector<int> follower_ids(const std::string& header) { return ids_with(header, 'f', kFollowerColumns.front()); }

TimeseriesWriter::TimeseriesWriter(std::ostream* os, std::vector<int> ids, std::vector<int> followers)
    : os_(os), ids_(std::move(ids)), followers_(std::move(followers)) {
  std::string h = "t_s,step";
  for (int id : ids_)
    for (const VehicleColumn& c : kVehicleColumns) h += ',' + vehicle_column(id, c.name);
  for (int id : followers_)
    for (const char* c : kFollowerColumns) h += ',' + follower_column(id, c);
  for (const char* c : kSwarmColumns) h += std::string(",") + c;
  *os_ << h << '\n';
}

void TimeseriesWriter::row(double t_s, std::int64_t k, const std::map<int, const VehicleStateMsg*>& by_id,
                           const std::map<int, FollowerCells>& judged, const SwarmCells& swarm) {
  w_.clear();
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f,%lld", t_s, static_cast<long long>(k));
  w_.raw(buf);
  for (int id : ids_) {
    const auto it = by_id.find(id);
    if (it == by_id.end()) {
      w_.empty(static_cast<int>(kVehicleColumns.size()));
      continue;
    }
    for (const VehicleColumn& c : kVehicleColumns) c.write(*it->second, &w_);
  }
  for (int id : followers_) {
    const auto it = judged.find(id);
    if (it == judged.end()) {
      w_.empty(static_cast<int>(kFollowerColumns.size()));
      continue;
    }
    const FollowerCells& f = it->second;
    for (int c = 0; c < 3; ++c) w_.number(f.error_m(c));
    w_.number(f.error_m.norm());
    for (int c = 0; c < 3; ++c) w_.number(f.desired_W_m(c));
  }
  w_.number(swarm.path_ref_W_m.x());
  w_.number(swarm.path_ref_W_m.y());
  w_.number(swarm.altitude_ref_m);
  if (std::isfinite(swarm.altitude_error_m)) w_.number(swarm.altitude_error_m);
  else w_.empty();
  if (swarm.pair[0] >= 0) {
    w_.number(swarm.min_separation_m);
    w_.integer(swarm.pair[0]);
    w_.integer(swarm.pair[1]);
  } else {
    w_.empty(3);
  }
  w_.integer(swarm.steady ? 1 : 0);
  w_.integer(swarm.turn_window ? 1 : 0);
  w_.end_row();
  os_->write(w_.line().data(), static_cast<std::streamsize>(w_.line().size()));
  os_->flush();
}

}  // namespace skein::monitor
