#include "skein/dds/convert.hpp"

#include "skein/control/attitude.hpp"
#include "skein/control/knots.hpp"

#include <cmath>
#include <vector>

namespace skein::dds {
namespace {

skein_msg_Vec3 v3(const Eigen::Vector3d& v) { return skein_msg_Vec3{v.x(), v.y(), v.z()}; }
Eigen::Vector3d v3(const skein_msg_Vec3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }
Eigen::Vector3d v3(const skein_msg_Vec3f& v) { return Eigen::Vector3d(v.x, v.y, v.z); }
template <class V>
bool finite(const V& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
/// A vector into a state of type Wire: its Vec3, or its Vec3f rounded to float.
template <class Wire>
auto v3w(const Eigen::Vector3d& v) {
  using V = decltype(Wire{}.p_W_m);
  using R = decltype(V{}.x);
  return V{static_cast<R>(v.x()), static_cast<R>(v.y()), static_cast<R>(v.z())};
}

/// Gives a sequence a buffer of its own for n elements (freed with its message).
template <class Seq, class T>
void own(Seq* seq, std::uint32_t n, T* buffer) {
  seq->_buffer = buffer;
  seq->_maximum = n;
  seq->_release = true;
}

/// A horizon (positions and velocities) into two sequences, as much as they hold; returns
/// the number of samples written.
/// Every knot_steps-th sample (knots.hpp; 1: every sample) into the sequences.
std::uint32_t put_horizon(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& v, int knot_steps,
                          dds_sequence_skein_msg_Vec3* ps, dds_sequence_skein_msg_Vec3* vs) {
  const auto K = static_cast<size_t>(std::max(1, knot_steps));
  const size_t knots = p.empty() ? 0 : (p.size() - 1) / K + 1;
  const auto n = static_cast<std::uint32_t>(std::min<size_t>(knots, ps->_maximum));
  ps->_length = vs->_length = n;
  for (std::uint32_t j = 0; j < n; ++j) {
    ps->_buffer[j] = v3(p[j * K]);
    vs->_buffer[j] = v3(v[j * K]);
  }
  return n;
}

/// What is wrong with a received horizon ("" when nothing).
std::string horizon_problem(const dds_sequence_skein_msg_Vec3& ps, const dds_sequence_skein_msg_Vec3& vs) {
  if (ps._length == 0 || ps._length != vs._length) return "empty horizon or position/velocity lengths differ";
  for (std::uint32_t j = 0; j < ps._length; ++j)
    if (!finite(ps._buffer[j]) || !finite(vs._buffer[j])) return "non-finite sample";
  return {};
}

/// The dense horizon: the samples, or with knot_steps > 1 the knots in their places and the
/// samples between made from them (knots.hpp), knot_steps samples of dt_s apart.
void get_horizon(const dds_sequence_skein_msg_Vec3& ps, const dds_sequence_skein_msg_Vec3& vs, int knot_steps,
                 double dt_s, std::vector<Eigen::Vector3d>* p, std::vector<Eigen::Vector3d>* v) {
  const auto K = static_cast<std::size_t>(std::max(1, knot_steps));
  p->resize((ps._length - 1) * K + 1);  // a horizon is never empty (horizon_problem)
  v->resize(p->size());
  for (std::uint32_t j = 0; j < ps._length; ++j) {
    (*p)[j * K] = v3(ps._buffer[j]);
    (*v)[j * K] = v3(vs._buffer[j]);
  }
  if (K > 1) skein::fill_between_knots(knot_steps, dt_s, p, v);
}

/// A horizon on the wire holds knots every K samples when the scenario says so: the wire's
/// dt_s is then the knot interval, K times the receiver's; *dt_s is the dense period.
std::string knots_problem(std::uint32_t length, double wire_dt_s, const Knots& k, double* dt_s) {
  *dt_s = wire_dt_s;
  if (k.steps <= 1) return {};
  if (length < 2) return "a horizon of knots needs at least two";
  if (std::abs(wire_dt_s - k.steps * k.dt_s) > 1e-9 * k.steps * k.dt_s)
    return "knot interval dt_s differs from the scenario's reference_knot_steps x control_dt_s";
  *dt_s = k.dt_s;
  return {};
}

/// Both state types (VehicleState, CompactVehicleState) have the same fields in the same
/// order; a compact one narrows each real to float.
template <class Wire>
void state_to_wire(const skein::VehicleStateMsg& m, const WireStamp& s, Wire* w) {
  w->vehicle_id = m.vehicle_id;
  w->step = m.step;
  w->t_s = static_cast<decltype(w->t_s)>(m.t_s);
  w->source_time_ns = s.source_time_ns;
  w->sequence_no = m.sequence;
  w->scenario_hash = s.scenario_hash;
  w->role = static_cast<uint8_t>(m.role);
  w->mode = static_cast<uint8_t>(m.mode);
  w->p_W_m = v3w<Wire>(m.p_W);
  w->v_W_mps = v3w<Wire>(m.v_W);
  w->euler_rad = v3w<Wire>(m.euler_rad);
  w->w_B_radps = v3w<Wire>(m.w_B);
  w->thrust_N = static_cast<decltype(w->thrust_N)>(m.thrust_N);
  w->attitude_cmd_rad = v3w<Wire>(m.attitude_cmd_rad);
  w->accel_z_cmd_mps2 = static_cast<decltype(w->accel_z_cmd_mps2)>(m.accel_z_cmd_mps2);
  w->formation_error_m = v3w<Wire>(m.formation_error_m);
  w->has_slot = m.has_slot;
  w->term = m.term;
  w->slot_id = m.slot_id;
  w->leader_lost = m.leader_lost;
  w->link_latency_s = static_cast<decltype(w->link_latency_s)>(m.link_latency_s);
  w->missed_deadlines = m.missed_deadlines;
  w->max_lateness_ms = static_cast<decltype(w->max_lateness_ms)>(m.max_lateness_ms);
  w->avoiding_id = m.avoiding_id;
  w->avoid_accel_W_mps2 = v3w<Wire>(Eigen::Vector3d(m.avoid_accel_mps2.x(), m.avoid_accel_mps2.y(), 0.0));
  w->consensus_W_m = v3w<Wire>(Eigen::Vector3d(m.consensus_m.x(), m.consensus_m.y(), 0.0));
  w->safety = static_cast<uint8_t>(m.safety);
  w->safety_beyond = m.safety_beyond;
  w->safety_accel_W_mps2 = v3w<Wire>(m.safety_accel_mps2);
  w->safety_stalest_s = static_cast<decltype(w->safety_stalest_s)>(m.safety_stalest_s);
  w->plan_tube_m = static_cast<decltype(w->plan_tube_m)>(m.plan_tube_m);
  w->plan_tube_rate_mps = static_cast<decltype(w->plan_tube_rate_mps)>(m.plan_tube_rate_mps);
  w->promise_dv_mps = static_cast<decltype(w->promise_dv_mps)>(m.promise_dv_mps);
  w->promise_dv_rate_mps2 = static_cast<decltype(w->promise_dv_rate_mps2)>(m.promise_dv_rate_mps2);
  w->truth_p_W_m = v3w<Wire>(m.truth_p_W);
  w->truth_v_W_mps = v3w<Wire>(m.truth_v_W);
}

template <class Wire>
std::string state_from_wire(const Wire& w, skein::VehicleStateMsg* m) {
  if (w.vehicle_id < 0 || w.vehicle_id > kMaxVehicleId) return "vehicle_id outside [0, 9999]";
  if (w.step < 0) return "negative step";
  if (w.role > 1) return "unknown role";
  if (w.mode > 2) return "unknown mode";
  if (w.safety > 3) return "unknown safety state";
  if (w.avoiding_id < -1 || w.avoiding_id > kMaxVehicleId) return "avoiding_id outside [-1, 9999]";
  if (w.slot_id < -1 || w.slot_id > kMaxVehicleId) return "slot_id outside [-1, 9999]";
  for (const auto* v : {&w.p_W_m, &w.v_W_mps, &w.euler_rad, &w.w_B_radps, &w.attitude_cmd_rad, &w.formation_error_m,
                        &w.avoid_accel_W_mps2, &w.consensus_W_m, &w.safety_accel_W_mps2, &w.truth_p_W_m, &w.truth_v_W_mps})
    if (!finite(*v)) return "non-finite vector field";
  if (!std::isfinite(w.t_s) || !std::isfinite(w.thrust_N) || !std::isfinite(w.accel_z_cmd_mps2) ||
      !std::isfinite(w.max_lateness_ms) || w.max_lateness_ms < 0 || !std::isfinite(w.link_latency_s) ||
      w.link_latency_s < 0 || !std::isfinite(w.safety_stalest_s) || w.safety_stalest_s < 0 ||
      !std::isfinite(w.plan_tube_m) || w.plan_tube_m < 0 || !std::isfinite(w.plan_tube_rate_mps) ||
      w.plan_tube_rate_mps < 0 || !std::isfinite(w.promise_dv_mps) || w.promise_dv_mps < 0 ||
      !std::isfinite(w.promise_dv_rate_mps2) || w.promise_dv_rate_mps2 < 0)
    return "non-finite scalar field";
  m->vehicle_id = w.vehicle_id;
  m->step = w.step;
  m->t_s = w.t_s;
  m->sequence = w.sequence_no;
  m->role = static_cast<skein::Role>(w.role);
  m->mode = static_cast<skein::Mode>(w.mode);
  m->p_W = v3(w.p_W_m);
  m->v_W = v3(w.v_W_mps);
  m->euler_rad = v3(w.euler_rad);
  m->thrust_tilt = skein::thrust_tilt(m->euler_rad);
  m->w_B = v3(w.w_B_radps);
  m->thrust_N = w.thrust_N;
  m->attitude_cmd_rad = v3(w.attitude_cmd_rad);
  m->accel_z_cmd_mps2 = w.accel_z_cmd_mps2;
  m->formation_error_m = v3(w.formation_error_m);
  m->has_slot = w.has_slot;
  m->term = w.term;
  m->slot_id = w.slot_id;
  m->leader_lost = w.leader_lost;
  m->link_latency_s = w.link_latency_s;
  m->missed_deadlines = w.missed_deadlines;
  m->max_lateness_ms = w.max_lateness_ms;
  m->truth_p_W = v3(w.truth_p_W_m);
  m->truth_v_W = v3(w.truth_v_W_mps);
  m->avoiding_id = w.avoiding_id;
  m->avoid_accel_mps2 = Eigen::Vector2d(w.avoid_accel_W_mps2.x, w.avoid_accel_W_mps2.y);
  m->consensus_m = Eigen::Vector2d(w.consensus_W_m.x, w.consensus_W_m.y);
  m->safety = static_cast<skein::SafetyState>(w.safety);
  m->safety_beyond = w.safety_beyond;
  m->safety_accel_mps2 = v3(w.safety_accel_W_mps2);
  m->safety_stalest_s = w.safety_stalest_s;
  m->plan_tube_m = w.plan_tube_m;
  m->plan_tube_rate_mps = w.plan_tube_rate_mps;
  m->promise_dv_mps = w.promise_dv_mps;
  m->promise_dv_rate_mps2 = w.promise_dv_rate_mps2;
  return {};
}

}  // namespace

void to_wire(const skein::VehicleStateMsg& m, const WireStamp& s, skein_msg_VehicleState* w) { state_to_wire(m, s, w); }
void to_wire(const skein::VehicleStateMsg& m, const WireStamp& s, skein_msg_CompactVehicleState* w) {
  state_to_wire(m, s, w);
}
std::string from_wire(const skein_msg_VehicleState& w, skein::VehicleStateMsg* m) { return state_from_wire(w, m); }
std::string from_wire(const skein_msg_CompactVehicleState& w, skein::VehicleStateMsg* m) { return state_from_wire(w, m); }

WireReference::WireReference(std::uint32_t capacity) {
  own(&msg_.p_W_m, capacity, dds_sequence_skein_msg_Vec3_allocbuf(capacity));
  own(&msg_.v_W_mps, capacity, dds_sequence_skein_msg_Vec3_allocbuf(capacity));
}

WireReference::~WireReference() { skein_msg_FormationReference_free(&msg_, DDS_FREE_CONTENTS); }

void to_wire(const skein::FormationRefMsg& m, const WireStamp& s, skein_msg_FormationReference* w, int knot_steps) {
  w->follower_id = m.follower_id;
  w->leader_id = m.leader_id;
  w->issue_step = m.issue_step;
  w->issue_t_s = m.issue_t_s;
  w->source_time_ns = s.source_time_ns;
  w->dt_s = m.dt_s * std::max(1, knot_steps);
  w->sequence_no = m.sequence;
  w->term = m.term;
  w->slot_id = m.slot_id;
  w->scenario_hash = s.scenario_hash;
  put_horizon(m.p_W, m.v_W, knot_steps, &w->p_W_m, &w->v_W_mps);
}

std::string from_wire(const skein_msg_FormationReference& w, skein::FormationRefMsg* m, const Knots& knots) {
  if (w.slot_id < -1 || w.slot_id > kMaxVehicleId) return "slot_id outside [-1, 9999]";
  if (w.follower_id < 0 || w.follower_id > kMaxVehicleId || w.leader_id < 0 || w.leader_id > kMaxVehicleId)
    return "id outside [0, 9999]";
  if (std::string why = horizon_problem(w.p_W_m, w.v_W_mps); !why.empty()) return why;
  if (!std::isfinite(w.dt_s) || w.dt_s <= 0 || !std::isfinite(w.issue_t_s)) return "bad time fields";
  double dt_s = 0;
  if (std::string why = knots_problem(w.p_W_m._length, w.dt_s, knots, &dt_s); !why.empty()) return why;
  m->follower_id = w.follower_id;
  m->leader_id = w.leader_id;
  m->issue_step = w.issue_step;
  m->issue_t_s = w.issue_t_s;
  m->dt_s = dt_s;
  m->sequence = w.sequence_no;
  m->term = w.term;
  m->slot_id = w.slot_id;
  get_horizon(w.p_W_m, w.v_W_mps, knots.steps, dt_s, &m->p_W, &m->v_W);
  return {};
}

WireTrajectory::WireTrajectory(std::uint32_t samples, std::uint32_t vehicles) {
  own(&msg_.p_W_m, samples, dds_sequence_skein_msg_Vec3_allocbuf(samples));
  own(&msg_.v_W_mps, samples, dds_sequence_skein_msg_Vec3_allocbuf(samples));
  own(&msg_.tangent_W, samples, dds_sequence_skein_msg_Vec2_allocbuf(samples));
  own(&msg_.slots, vehicles, dds_sequence_skein_msg_SlotOf_allocbuf(vehicles));
}

WireTrajectory::~WireTrajectory() { skein_msg_LeaderTrajectory_free(&msg_, DDS_FREE_CONTENTS); }

void to_wire(const skein::LeaderTrajectoryMsg& m, const WireStamp& s, skein_msg_LeaderTrajectory* w, int knot_steps) {
  const auto K = static_cast<std::uint32_t>(std::max(1, knot_steps));
  w->leader_id = m.leader_id;
  w->issue_step = m.issue_step;
  w->issue_t_s = m.issue_t_s;
  w->source_time_ns = s.source_time_ns;
  w->dt_s = m.dt_s * K;
  w->sequence_no = m.sequence;
  w->scenario_hash = s.scenario_hash;
  w->term = m.term;
  w->rebase_slot = m.rebase_slot;
  const std::uint32_t n = put_horizon(m.p_W, m.v_W, knot_steps, &w->p_W_m, &w->v_W_mps);
  w->tangent_W._length = n;
  for (std::uint32_t j = 0; j < n; ++j)
    w->tangent_W._buffer[j] = skein_msg_Vec2{m.tangent_W[j * K].x(), m.tangent_W[j * K].y()};
  w->slots._length = static_cast<std::uint32_t>(std::min<size_t>(m.slots.size(), w->slots._maximum));
  for (std::uint32_t i = 0; i < w->slots._length; ++i)
    w->slots._buffer[i] = skein_msg_SlotOf{m.slots[i].first, m.slots[i].second};
}

std::string from_wire(const skein_msg_LeaderTrajectory& w, skein::LeaderTrajectoryMsg* m, const Knots& knots) {
  if (w.leader_id < 0 || w.leader_id > kMaxVehicleId) return "id outside [0, 9999]";
  if (w.rebase_slot < -1 || w.rebase_slot > kMaxVehicleId) return "rebase_slot outside [-1, 9999]";
  if (w.p_W_m._length == 0 || w.p_W_m._length != w.v_W_mps._length || w.p_W_m._length != w.tangent_W._length)
    return "empty horizon or position/velocity/tangent lengths differ";
  if (!std::isfinite(w.dt_s) || w.dt_s <= 0 || !std::isfinite(w.issue_t_s)) return "bad time fields";
  if (std::string why = horizon_problem(w.p_W_m, w.v_W_mps); !why.empty()) return why;
  double dt_s = 0;
  if (std::string why = knots_problem(w.p_W_m._length, w.dt_s, knots, &dt_s); !why.empty()) return why;
  for (std::uint32_t j = 0; j < w.tangent_W._length; ++j)
    if (!std::isfinite(w.tangent_W._buffer[j].x) || !std::isfinite(w.tangent_W._buffer[j].y)) return "non-finite sample";
  for (std::uint32_t i = 0; i < w.slots._length; ++i)
    if (w.slots._buffer[i].vehicle_id < 0 || w.slots._buffer[i].vehicle_id > kMaxVehicleId || w.slots._buffer[i].slot_id < 0 ||
        w.slots._buffer[i].slot_id > kMaxVehicleId)
      return "slot assignment id outside [0, 9999]";
  m->leader_id = w.leader_id;
  m->issue_step = w.issue_step;
  m->issue_t_s = w.issue_t_s;
  m->dt_s = dt_s;
  m->sequence = w.sequence_no;
  m->term = w.term;
  m->rebase_slot = w.rebase_slot;
  get_horizon(w.p_W_m, w.v_W_mps, knots.steps, dt_s, &m->p_W, &m->v_W);
  const auto K = static_cast<std::size_t>(std::max(1, knots.steps));
  m->tangent_W.resize(m->p_W.size());
  for (std::uint32_t j = 0; j < w.tangent_W._length; ++j)
    m->tangent_W[j * K] = Eigen::Vector2d(w.tangent_W._buffer[j].x, w.tangent_W._buffer[j].y);
  if (K > 1) skein::fill_tangents_between_knots(knots.steps, &m->tangent_W);
  m->slots.resize(w.slots._length);
  for (std::uint32_t i = 0; i < w.slots._length; ++i) m->slots[i] = {w.slots._buffer[i].vehicle_id, w.slots._buffer[i].slot_id};
  return {};
}

}  // namespace skein::dds
