#include "skein/link/record.hpp"

#include <cerrno>
#include <charconv>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>

namespace skein {
namespace {

/// Calls f(name, field) for every scalar field of a state message, in column order: the
/// one list the header, the writer and the reader share.
template <class M, class F>
void visit(M& m, F&& f) {
  static const char* const xyz[3] = {"x", "y", "z"};
  auto vec = [&](const char* prefix, const char* unit, auto& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) f(std::string(prefix) + xyz[i] + unit, v(i));
  };
  f("vehicle_id", m.vehicle_id);
  f("step", m.step);
  f("t_s", m.t_s);
  f("sequence", m.sequence);
  f("role", m.role);
  f("mode", m.mode);
  vec("", "_m", m.p_W);
  vec("v", "_mps", m.v_W);
  f("roll_rad", m.euler_rad(0));
  f("pitch_rad", m.euler_rad(1));
  f("yaw_rad", m.euler_rad(2));
  vec("w", "_radps", m.w_B);
  f("thrust_N", m.thrust_N);
  f("roll_cmd_rad", m.attitude_cmd_rad(0));
  f("pitch_cmd_rad", m.attitude_cmd_rad(1));
  f("yaw_cmd_rad", m.attitude_cmd_rad(2));
  f("az_cmd_mps2", m.accel_z_cmd_mps2);
  vec("err_", "_m", m.formation_error_m);
  f("has_slot", m.has_slot);
  f("term", m.term);
  f("slot_id", m.slot_id);
  f("leader_lost", m.leader_lost);
  f("link_latency_s", m.link_latency_s);
  f("missed_deadlines", m.missed_deadlines);
  f("max_lateness_ms", m.max_lateness_ms);
  f("avoiding_id", m.avoiding_id);
  vec("avoid_a", "_mps2", m.avoid_accel_mps2);
  vec("consensus_", "_m", m.consensus_m);
  f("safety", m.safety);
  f("safety_beyond", m.safety_beyond);
  vec("safety_a", "_mps2", m.safety_accel_mps2);
  f("safety_stalest_s", m.safety_stalest_s);
  f("plan_tube_m", m.plan_tube_m);
  f("plan_tube_rate_mps", m.plan_tube_rate_mps);
  f("promise_dv_mps", m.promise_dv_mps);
  f("promise_dv_rate_mps2", m.promise_dv_rate_mps2);
  vec("truth_", "_m", m.truth_p_W);
  vec("truth_v", "_mps", m.truth_v_W);
}

void put(std::string* s, double v) {
  char b[32];  // the shortest text that reads back as the same double
  const auto r = std::to_chars(b, b + sizeof b, v);
  s->append(b, r.ptr);
}
void put(std::string* s, std::int64_t v) { *s += std::to_string(v); }
void put(std::string* s, std::int32_t v) { *s += std::to_string(v); }
void put(std::string* s, std::uint32_t v) { *s += std::to_string(v); }
void put(std::string* s, bool v) { *s += v ? '1' : '0'; }
void put(std::string* s, Role v) { *s += to_string(v); }
void put(std::string* s, Mode v) { *s += to_string(v); }
void put(std::string* s, SafetyState v) { *s += to_string(v); }

bool get(const std::string& c, double* v) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(c.c_str(), &end);
  return !c.empty() && *end == '\0' && errno == 0;
}
template <class I>
bool get_int(const std::string& c, I* v, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(c.c_str(), &end, 10);
  if (c.empty() || *end != '\0' || errno != 0 || x < lo || x > hi) return false;
  *v = static_cast<I>(x);
  return true;
}
bool get(const std::string& c, std::int64_t* v) { return get_int(c, v, INT64_MIN, INT64_MAX); }
bool get(const std::string& c, std::int32_t* v) { return get_int(c, v, INT32_MIN, INT32_MAX); }
bool get(const std::string& c, std::uint32_t* v) { return get_int(c, v, 0, UINT32_MAX); }
bool get(const std::string& c, bool* v) {
  if (c != "0" && c != "1") return false;
  *v = c == "1";
  return true;
}
bool get(const std::string& c, Role* v) {
  for (Role r : {Role::Leader, Role::Follower})
    if (c == to_string(r)) {
      *v = r;
      return true;
    }
  return false;
}
bool get(const std::string& c, Mode* v) {
  for (Mode m : {Mode::Tracking, Mode::Extrapolating, Mode::Hover})
    if (c == to_string(m)) {
      *v = m;
      return true;
    }
  return false;
}
bool get(const std::string& c, SafetyState* v) {
  for (SafetyState m : {SafetyState::Off, SafetyState::Idle, SafetyState::Active, SafetyState::Fallback})
    if (c == to_string(m)) {
      *v = m;
      return true;
    }
  return false;
}

}  // namespace

const std::string& state_record_header() {
  static const std::string h = [] {
    std::string s;
    VehicleStateMsg m;
    visit(m, [&](const std::string& name, auto&) { s += (s.empty() ? "" : ",") + name; });
    return s;
  }();
  return h;
}

int state_record_columns() {
  static const int n = [] {
    int c = 0;
    VehicleStateMsg m;
    visit(m, [&](const std::string&, auto&) { ++c; });
    return c;
  }();
  return n;
}

void append_state_record(const VehicleStateMsg& m, std::string* line) {
  bool first = true;
  visit(m, [&](const std::string&, const auto& v) {
    if (!first) *line += ',';
    first = false;
    put(line, v);
  });
}

bool parse_state_record(std::string_view line, VehicleStateMsg* m) {
  VehicleStateMsg r;
  bool ok = true;
  std::size_t at = 0;
  bool end = false;
  visit(r, [&](const std::string&, auto& v) {
    if (!ok || end) {
      ok = false;
      return;
    }
    const std::size_t comma = line.find(',', at);
    const std::string cell(line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    end = comma == std::string_view::npos;
    at = comma + 1;
    ok = get(cell, &v);
  });
  if (ok) *m = r;
  return ok;
}

}  // namespace skein
