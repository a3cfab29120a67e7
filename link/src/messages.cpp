#include "skein/link/messages.hpp"

#include <cmath>

namespace skein {

const char* to_string(Role r) { return r == Role::Leader ? "leader" : "follower"; }

const char* to_string(Mode m) {
  switch (m) {
    case Mode::Tracking: return "tracking";
    case Mode::Extrapolating: return "extrapolating";
    case Mode::Hover: return "hover";
  }
  return "unknown";
}

const char* to_string(SafetyState s) {
  switch (s) {
    case SafetyState::Off: return "off";
    case SafetyState::Idle: return "idle";
    case SafetyState::Active: return "active";
    case SafetyState::Fallback: return "fallback";
  }
  return "unknown";
}

bool all_finite(const VehicleStateMsg& m) {
  return std::isfinite(m.t_s) && m.p_W.allFinite() && m.v_W.allFinite() && m.euler_rad.allFinite() &&
         m.w_B.allFinite() && std::isfinite(m.thrust_N) && m.attitude_cmd_rad.allFinite() &&
         std::isfinite(m.accel_z_cmd_mps2) && m.formation_error_m.allFinite() && std::isfinite(m.max_lateness_ms) &&
         m.avoid_accel_mps2.allFinite() && m.consensus_m.allFinite() && m.truth_p_W.allFinite() && m.truth_v_W.allFinite() &&
         std::isfinite(m.link_latency_s) && m.safety_accel_mps2.allFinite() && std::isfinite(m.safety_stalest_s) &&
         std::isfinite(m.plan_tube_m) && std::isfinite(m.plan_tube_rate_mps) && std::isfinite(m.promise_dv_mps) &&
         std::isfinite(m.promise_dv_rate_mps2);
}

namespace {
// Through a volatile float: GCC 12.2's SLP vectorizer (-O2 and above) left some elements of
// adjacent vectors unrounded when this was a plain double -> float -> double cast (a plain C
// reproduction: two arrays of three doubles rounded in two loops). test_wire checks every field.
double single(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}
template <class V>
void single(V* v) {
  for (Eigen::Index i = 0; i < v->size(); ++i) (*v)[i] = single((*v)[i]);
}
}  // namespace

void round_to_single(VehicleStateMsg* m) {
  single(&m->p_W);
  single(&m->v_W);
  single(&m->euler_rad);
  single(&m->w_B);
  m->thrust_N = single(m->thrust_N);
  single(&m->attitude_cmd_rad);
  m->accel_z_cmd_mps2 = single(m->accel_z_cmd_mps2);
  single(&m->formation_error_m);
  m->link_latency_s = single(m->link_latency_s);
  m->max_lateness_ms = single(m->max_lateness_ms);
  single(&m->avoid_accel_mps2);
  single(&m->consensus_m);
  single(&m->safety_accel_mps2);
  m->safety_stalest_s = single(m->safety_stalest_s);
  m->plan_tube_m = single(m->plan_tube_m);
  m->plan_tube_rate_mps = single(m->plan_tube_rate_mps);
  m->promise_dv_mps = single(m->promise_dv_mps);
  m->promise_dv_rate_mps2 = single(m->promise_dv_rate_mps2);
  single(&m->truth_p_W);
  single(&m->truth_v_W);
}

void FormationRefMsg::sample(std::int64_t k, Eigen::Vector3d* p, Eigen::Vector3d* v) const {
  const std::int64_t n = static_cast<std::int64_t>(p_W.size());
  const std::int64_t j = k - issue_step;
  if (j <= 0) {
    *v = v_W.front();
    *p = p_W.front() + static_cast<double>(j) * dt_s * v_W.front();
  } else if (j < n) {
    *p = p_W[j];
    *v = v_W[j];
  } else {
    *v = v_W.back();
    *p = p_W.back() + static_cast<double>(j - (n - 1)) * dt_s * v_W.back();
  }
}

}  // namespace skein
