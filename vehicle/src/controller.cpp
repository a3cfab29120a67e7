#include "skein/vehicle/controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "skein/control/assignment.hpp"
#include "skein/control/knots.hpp"

namespace skein {
namespace {

MpcSettings mpc_settings(const ControllerParams& c) {
  MpcSettings s;
  s.horizon_steps = c.horizon_steps;
  s.control_moves = c.control_moves;
  s.block_steps = c.block_steps;
  s.output_weights = Eigen::Vector2d(c.mpc_weight_position, c.mpc_weight_velocity);
  s.move_weight = c.mpc_weight_move;
  return s;
}

LqtSettings lqt_settings(const ControllerParams& c) {
  LqtSettings s;
  s.preview_steps = c.horizon_steps;
  s.output_weights = Eigen::Vector2d(c.lqt_weight_altitude, c.lqt_weight_climb_rate);
  s.input_weight = c.lqt_weight_accel;
  return s;
}

/// Vehicle id's index in the heard memory (and its links), -1 when it is none of the scenario's.
int heard_index(const ControllerState& st, int id) {
  const auto i = static_cast<size_t>(id);
  return id >= 0 && i < st.heard_at.size() ? st.heard_at[i] : -1;
}

Eigen::MatrixXd position_velocity_output() {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 4);
  C(0, 0) = 1.0;
  C(1, 1) = 1.0;
  return C;
}

}  // namespace

ControllerState ControllerState::initial(const Scenario& sc, int id) {
  ControllerState s;
  s.id = id;
  const VehicleSpec& self = sc.spec(id);
  s.role = self.role;
  s.yaw_hold_rad = self.initial_yaw_rad;
  s.listen_at_W = self.initial_position_m;
  PlanTubeParams tube;
  tube.commit_s = sc.safety.intent_max_age_s;
  tube.margin_m = sc.safety.tube_margin_m;
  tube.rate_margin_mps = sc.safety.tube_rate_margin_mps;
  tube.dt_s = sc.control_dt_s;
  s.tube = PlanTube(tube);
  MotionPromiseParams promise;
  promise.commit_s = sc.safety.intent_max_age_s;
  promise.rate_margin_mps = sc.safety.tube_rate_margin_mps;
  promise.dt_s = sc.control_dt_s;
  s.promise = MotionPromise(promise);
  const double radius = sc.listen_radius_m();
  // Heard wherever they are: every vehicle that can lead (the scenario's leader and the
  // witnesses, among whom a new leader is elected) and its consensus neighbours.
  if (std::isfinite(radius)) {
    s.listen_ids = sc.election_witnesses();
    s.listen_ids.push_back(sc.leader_id());
    if (const auto nb = sc.controller.consensus.neighbours.find(id);
        !sc.controller.consensus.all_to_all && nb != sc.controller.consensus.neighbours.end())
      s.listen_ids.insert(s.listen_ids.end(), nb->second.begin(), nb->second.end());
    std::sort(s.listen_ids.begin(), s.listen_ids.end());
    s.listen_ids.erase(std::unique(s.listen_ids.begin(), s.listen_ids.end()), s.listen_ids.end());
  }
  // In the scenario's order; listening within a radius, in id order (a vehicle heard anew
  // is inserted at its place).
  std::vector<const VehicleSpec*> by_id;
  for (const VehicleSpec& v : sc.vehicles) by_id.push_back(&v);
  if (std::isfinite(radius))
    std::sort(by_id.begin(), by_id.end(), [](const VehicleSpec* a, const VehicleSpec* b) { return a->id < b->id; });
  s.avoidance.reserve(std::min<size_t>(sc.vehicles.size(), 64));
  // Before its first sample a vehicle is known by the scenario alone: where it starts, and,
  // when that is its slot, the plan it holds there (plan_tube.hpp), so that a slow link's
  // first second is not flown against every neighbour's reach.
  const FormationSchedule schedule = sc.schedule();
  const Eigen::Vector3d leader_start = sc.spec(sc.leader_id()).initial_position_m;
  const Eigen::Vector2d tangent0 = PathReference(sc.path).at(0.0).tangent_W;
  auto starts_on_slot = [&](const VehicleSpec& v) {
    return v.role == Role::Leader ||
           (v.initial_position_m - formation_point(leader_start, tangent0, schedule.offset(v.id, 0.0))).norm() <= 1e-6;
  };
  for (const VehicleSpec* v : by_id) {
    if (static_cast<size_t>(v->id) >= s.heard_at.size())
      s.heard_at.resize(static_cast<size_t>(v->id) + 1, ControllerState::kNone);
    const bool listened = !std::isfinite(radius) || (v->initial_position_m - self.initial_position_m).norm() <= radius ||
                          std::binary_search(s.listen_ids.begin(), s.listen_ids.end(), v->id);
    if (!listened) {
      s.heard_at[static_cast<size_t>(v->id)] = ControllerState::kNotHeard;
      continue;
    }
    HeardState m;
    m.vehicle_id = v->id;
    m.role = v->role;
    m.p_W = v->initial_position_m;
    m.term = 1;
    if (v->id == id) {
      s.starts_on_slot = starts_on_slot(*v);
      s.start_W = v->initial_position_m;
      // Known by every neighbour to hold its plan there since before the flight.
      if (s.starts_on_slot && sc.safety.enabled && sc.safety.intent) s.tube.settle();
    }
    if (sc.safety.enabled) {
      m.safety = SafetyState::Idle;  // every vehicle of a scenario filters as it says
      if (sc.safety.intent && starts_on_slot(*v)) {
        m.has_slot = true;
        m.tube = Tube{sc.safety.tube_margin_m, sc.safety.tube_rate_margin_mps};
      }
    }
    s.heard_at[static_cast<size_t>(v->id)] = static_cast<int>(s.heard.size());
    s.heard.push_back(m);
  }
  s.state_links.resize(s.heard.size());
  s.ref_links.resize(s.heard.size());
  s.view = Leadership{sc.leader_id(), 1};
  return s;
}

ControllerWorkspace::ControllerWorkspace(const FormationController& c) {
  const FormationControllerParams& p = c.params();
  const int Np = p.controller.horizon_steps;
  refs_x.resize(2, Np);
  refs_y.resize(2, Np);
  refs_z.resize(2, Np);
  xa.resize(c.horizontal().augmented_states());
  dU.resize(p.controller.control_moves);
  // Every vehicle can take the lead: the leader's buffers are sized for all of them.
  traj.resize(Np + 1);
  tangents.resize(static_cast<size_t>(Np + 1));
  Xa.resize(c.horizontal().augmented_states(), 2);
  dUa.resize(p.controller.control_moves, 2);
  Y.resize(static_cast<Eigen::Index>(Np) * c.horizontal().outputs(), 2);
  z_pred.resize(2, Np);
  lqt.v.resize(2, Np);
  const Eigen::Index n = Np + 1;
  ring_x.resize(2, 2 * n);
  ring_y.resize(2, 2 * n);
  ring_z.resize(2, 2 * n);
  ring_t.resize(static_cast<size_t>(2 * n));
  ring_step.assign(static_cast<size_t>(n), -1);
  references.psi_dot.reserve(static_cast<size_t>(n));
  references.slots.reserve(static_cast<size_t>(p.vehicle_count));
  references.offsets.reserve(static_cast<size_t>(p.vehicle_count));
  // What a vehicle hears is bounded when it listens within a radius: reserve up to a
  // neighbourhood, and grow past it if one is denser.
  const auto many = static_cast<size_t>(std::min(p.vehicle_count, 256));
  watched.reserve(many);
  neighbours.reserve(many);
  heard.reserve(many + 1);
  fresh.states.reserve(many);
}

FormationControllerParams FormationControllerParams::from_scenario(const Scenario& sc) {
  FormationControllerParams p;
  p.control_dt_s = sc.control_dt_s;
  p.controller = sc.controller;
  p.avoidance = sc.avoidance;
  p.safety = sc.safety;
  p.safety_bounds = sc.safety_bounds();
  p.vehicle = sc.vehicle;
  p.path = sc.path;
  p.altitude = sc.altitude;
  p.schedule = sc.schedule();
  p.leader_id = sc.leader_id();
  p.follower_ids = sc.follower_ids();
  p.vehicle_count = static_cast<int>(sc.vehicles.size());
  p.listen_radius_m = sc.listen_radius_m();
  p.witnesses = sc.election_witnesses();
  for (const int w : p.witnesses) {
    if (static_cast<size_t>(w) >= p.votes.size()) p.votes.resize(static_cast<size_t>(w) + 1, false);
    p.votes[static_cast<size_t>(w)] = true;
  }
  if (p.listening()) p.controller.consensus.radius_m = p.listen_radius_m;
  return p;
}

FormationController::FormationController(FormationControllerParams params)
    : p_(std::move(params)),
      horizontal_(plant::discretize_zoh(inner_loop_model(p_.vehicle, p_.controller.attitude), p_.control_dt_s),
                  position_velocity_output(), mpc_settings(p_.controller)),
      vertical_(plant::discretize_zoh(vertical_model(p_.vehicle), p_.control_dt_s), Eigen::MatrixXd::Identity(2, 2),
                lqt_settings(p_.controller)),
      path_(p_.path),
      altitude_(p_.altitude),
      avoider_(p_.avoidance, p_.vehicle.gravity_mps2 * std::tan(p_.controller.attitude.tilt_limit_rad)),
      safety_(p_.safety, p_.safety_bounds),
      safety_far_(SafetyReach::of(p_.safety, p_.safety_bounds, p_.vehicle.gravity_mps2)) {}

FormationController::SafetyReach FormationController::SafetyReach::of(const SafetyParams& p, const SafetyBounds& b,
                                                                     double g) {
  // safety.hpp: a neighbour's sample flown on for s <= period + max_age + lag, at an
  // acceleration known over period + lag (here up to 3 g), within the filter's range and
  // its staleness ball; the vehicle itself over the lag at up to 3 g (its speed is the
  // caller's).
  SafetyReach r;
  r.horizon_s = b.period_s + p.max_age_s + b.lag_s;
  r.reach_m = p.range_m + 0.5 * b.accel_mps2 * p.max_age_s * p.max_age_s +
              3.0 * g * (b.period_s + b.lag_s) * r.horizon_s + 1.5 * g * b.lag_s * b.lag_s;
  return r;
}

void FormationController::step(std::int64_t k, const Estimate& own, const Inbox& received, ControllerState* st,
                               ControllerWorkspace* ws, ControllerOutput* out) const {
  const plant::QuadrotorState& x = own.x;
  const Inbox& inbox = receive(k, own, received, st, ws);
  const double t = static_cast<double>(k) * p_.control_dt_s;
  out->avoidance = AvoidanceCommand{};
  update_leadership(k, received, st, ws, out);
  const bool blind = avoid(k, t, x, inbox, st, ws, out);
  const Eigen::Vector3d d = p_.controller.disturbance_feedforward ? own.accel_disturbance_W : Eigen::Vector3d::Zero();
  if (p_.safety.enabled) observe_neighbours(k, own, st, ws);
  if (st->role == Role::Leader) {
    lead(k, x, d, st, ws, out);
  } else {
    out->references.clear();
    follow(k, x, d, inbox, blind, st, ws, out);
  }
  publish_state(k, t, x, st, *ws, out);
}

const Inbox& FormationController::receive(std::int64_t k, const Estimate& own, const Inbox& received,
                                          ControllerState* st, ControllerWorkspace* ws) const {
  // What the links deliver, measured before anything is judged by age.
  for (const VehicleStateMsg* o : received.states)
    if (const int i = heard_index(*st, o->vehicle_id); i >= 0)
      st->state_links[static_cast<size_t>(i)].observe(o->step, k, p_.control_dt_s);
  if (const FormationRefMsg* r = received.reference)
    if (const int i = heard_index(*st, r->leader_id); i >= 0)
      st->ref_links[static_cast<size_t>(i)].observe(r->issue_step, k, p_.control_dt_s);
  // The last reference given is held: a follower whose view has moved to a new leader
  // flies it until that leader's first one comes (transports read only the view leader's
  // link), as it would fly it on through a loss.
  if (const FormationRefMsg* r = received.reference)
    if (!st->has_held_ref || r->issue_step != st->held_ref.issue_step || r->leader_id != st->held_ref.leader_id) {
      st->held_ref = *r;  // same horizon length every time: no allocation after the first
      st->has_held_ref = true;
    }
  Inbox& inbox = ws->fresh;
  inbox.reference = received.reference ? received.reference : st->has_held_ref ? &st->held_ref : nullptr;
  inbox.states.clear();
  for (const VehicleStateMsg* o : received.states)
    if (static_cast<double>(k - o->step) * p_.control_dt_s <=
        p_.controller.state_timeout_s + tolerance_s(*st, o->vehicle_id, TopicClass::States) + 1e-9)
      inbox.states.push_back(o);
  // The incremental MPC differences successive states: a fix's correction moves the
  // remembered previous state with it (estimator.hpp).
  for (int a = 0; a < 2; ++a) {
    st->xm_prev[a](0) += own.correction_p_W(a);
    st->xm_prev[a](1) += own.correction_v_W(a);
  }
  // What was last heard of every vehicle is remembered, from its start position on.
  // Listening within a radius, a vehicle is remembered once heard within it (a transport
  // may deliver more: skein-agent hears the whole topic, and remembers what the bus would
  // have delivered), and forgotten once heard beyond it and a metre more (so that one on
  // the edge is not forgotten and heard again at every step). One that falls silent is
  // remembered where it was last heard, as every vehicle is when all listen.
  const double r = p_.listen_radius_m, in2 = r * r, out2 = (r + 1.0) * (r + 1.0);
  auto named = [&](int id) { return std::binary_search(st->listen_ids.begin(), st->listen_ids.end(), id); };
  for (const VehicleStateMsg* o : received.states) {
    const auto id = static_cast<size_t>(o->vehicle_id);
    if (id >= st->heard_at.size() || st->heard_at[id] == ControllerState::kNone) continue;  // not of the scenario
    if (st->heard_at[id] == ControllerState::kNotHeard) {
      if ((o->p_W - st->listen_at_W).squaredNorm() > in2 && !named(o->vehicle_id)) continue;
      remember(st, o->vehicle_id);
    }
    HeardState& h = st->heard[static_cast<size_t>(st->heard_at[id])];
    if (o->step >= h.step) h = HeardState(*o);
    if (p_.listening() && (h.p_W - own.x.p_W).squaredNorm() > out2 && !named(o->vehicle_id)) forget(st, o->vehicle_id);
  }
  return inbox;
}

void FormationController::remember(ControllerState* st, int id) {
  const auto at = std::lower_bound(st->heard.begin(), st->heard.end(), id,
                                   [](const HeardState& h, int v) { return h.vehicle_id < v; });
  const auto i = at - st->heard.begin();
  HeardState m;
  m.vehicle_id = id;
  m.step = -1;  // older than anything heard: the first sample replaces it
  st->heard.insert(at, m);
  st->state_links.insert(st->state_links.begin() + i, LinkEstimate{});
  st->ref_links.insert(st->ref_links.begin() + i, LinkEstimate{});
  reindex(st, static_cast<size_t>(i));
}

void FormationController::forget(ControllerState* st, int id) {
  const auto i = static_cast<size_t>(heard_index(*st, id));
  st->heard.erase(st->heard.begin() + static_cast<std::ptrdiff_t>(i));
  st->state_links.erase(st->state_links.begin() + static_cast<std::ptrdiff_t>(i));
  st->ref_links.erase(st->ref_links.begin() + static_cast<std::ptrdiff_t>(i));
  st->heard_at[static_cast<size_t>(id)] = ControllerState::kNotHeard;
  reindex(st, i);
}

void FormationController::reindex(ControllerState* st, size_t from) {
  for (size_t j = from; j < st->heard.size(); ++j)
    st->heard_at[static_cast<size_t>(st->heard[j].vehicle_id)] = static_cast<int>(j);
}

void FormationController::interest(const ControllerState& st, Interest* out) const {
  out->ids.clear();
  if (!p_.listening()) {
    out->radius_m = std::numeric_limits<double>::infinity();
    return;
  }
  out->p_W = st.listen_at_W;
  out->radius_m = p_.listen_radius_m;
  // The grid finds whoever is within the radius of where the vehicle was; named are those
  // it remembers that may not be: near the edge, or last heard before the last step.
  out->ids = st.listen_ids;
  const double inner = p_.listen_radius_m - 1.0, inner2 = inner > 0 ? inner * inner : -1.0;
  for (const HeardState& h : st.heard)
    if (h.step + 1 < st.last_step || (h.p_W - st.listen_at_W).squaredNorm() > inner2) out->ids.push_back(h.vehicle_id);
  std::sort(out->ids.begin(), out->ids.end());
  out->ids.erase(std::unique(out->ids.begin(), out->ids.end()), out->ids.end());
}

void FormationController::update_leadership(std::int64_t k, const Inbox& received, ControllerState* st,
                                            ControllerWorkspace* ws, ControllerOutput* out) const {
  out->event = LeadershipEvent::None;
  if (p_.controller.election) {
    ws->heard.clear();
    auto votes = [&](int id) { return static_cast<size_t>(id) < p_.votes.size() && p_.votes[static_cast<size_t>(id)]; };
    // Only voters, leaders and the view's leader can change the result (leadership.hpp).
    for (const HeardState& h : st->heard)
      if (h.vehicle_id != st->id)
        if (const bool v = votes(h.vehicle_id); v || h.role == Role::Leader || h.vehicle_id == st->view.leader)
          ws->heard.push_back(Heard{h.vehicle_id, h.role, h.term, h.step, h.leader_lost, v});
    if (const FormationRefMsg* r = received.reference)  // a reference is the leader's heartbeat too
      ws->heard.push_back(Heard{r->leader_id, Role::Leader, r->term, r->issue_step, false, votes(r->leader_id)});
    // The leader's heartbeats come on both of its links: the wider margin.
    const double tol = std::max(tolerance_s(*st, st->view.leader, TopicClass::States),
                                tolerance_s(*st, st->view.leader, TopicClass::References));
    const auto live = static_cast<std::int64_t>(std::ceil((p_.controller.leader_timeout_s + tol) / p_.control_dt_s - 1e-9));
    const ElectionResult e =
        elect(st->id, st->role, st->view, ws->heard, k, live, static_cast<int>(p_.witnesses.size()), votes(st->id));
    if (e.view.leader != st->view.leader || e.view.term != st->view.term) st->view_since_step = k;
    st->view = e.view;
    st->leader_lost = e.leader_lost;
    if (e.took_over) {
      // Re-based on itself: the new leader keeps flying its slot along the path, and the
      // formation keeps its shape around the old leader's place (docs/faults.md).
      st->role = Role::Leader;
      st->rebase_slot = st->flown_slot;
      assign_slots(k, st);
      out->event = LeadershipEvent::TookOver;
    } else if (e.stepped_down) {
      st->role = Role::Follower;
      st->hovering = false;
      out->event = LeadershipEvent::SteppedDown;
    }
  }
}

bool FormationController::avoid(std::int64_t k, double t, const plant::QuadrotorState& x, const Inbox& inbox,
                                ControllerState* st, ControllerWorkspace* ws, ControllerOutput* out) const {
  if (!p_.avoidance.enabled) return false;
  bool blind = false;
  ws->watched.clear();
  const bool leading = st->role == Role::Leader;
  // A vehicle holds its slot while it tracks it, or while it publishes a plan there (a
  // follower hovering where it starts, before the path: its tube bounds its error).
  const Tube& own = st->tube.last();
  const bool holding = leading || st->has_slot || own.holds();
  const double e_i = leading ? 0.0 : (st->has_slot ? st->formation_error_m : own.c_m);
  const FlownSlot mine = FlownSlot::of(*st);
  // Of an inbox's state or of one heard: its slot and how far it is from it.
  auto exempt = [&](int id, Role role, int slot_id, bool has_slot, double error_m, double tube_m) {
    if (!holding || !(has_slot || role == Role::Leader || tube_m > 0.0)) return false;
    const double e_j = has_slot || role == Role::Leader ? error_m : tube_m;
    return slot_gap_m(mine, FlownSlot{id, role, slot_id}, t) - e_i - e_j >= p_.avoidance.safe_radius_m;
  };
  // Settled on a plan that crosses no other slot, it leaves a known neighbour off its own
  // to give way, as its safety filter does (safety.hpp): dodging, it would leave its plan
  // and the promise that neighbour may be judging it by.
  const bool intent = p_.safety.enabled && p_.safety.intent;
  const bool settled = intent && own.holds() && st->tube.settled() && st->promise.last().holds();
  auto age_s = [&](std::int64_t step) { return static_cast<double>(k - step) * p_.control_dt_s; };
  auto relied_on = [&](std::int64_t step) { return age_s(step) <= p_.safety.intent_max_age_s + 1e-9; };
  auto defers_to = [&](const VehicleStateMsg& o) {
    return settled && (o.safety == SafetyState::Idle || o.safety == SafetyState::Active) && !(o.plan_tube_m > 0.0) &&
           relied_on(o.step);
  };
  for (const VehicleStateMsg* o : inbox.states)
    if (!exempt(o->vehicle_id, o->role, o->slot_id, o->has_slot, o->formation_error_m.norm(), o->plan_tube_m) &&
        !defers_to(*o))
      ws->watched.push_back(o);
  // Blind: a nearby vehicle that does not hold a distant slot, last heard too long ago to
  // be predicted (a follower then stops where it is: docs/network.md). Not one whose motion
  // promise still bounds it for the safety filter (motion_promise.hpp). Without the hover
  // on 1 s links, crossing followers outside the filter's conditions collided (0.06 m).
  for (const HeardState& h : st->heard)
    if (h.vehicle_id != st->id && age_s(h.step) > p_.avoidance.blind_after_s &&
        !(intent && h.promise.holds() && h.safety != SafetyState::Off && relied_on(h.step)) &&
        (h.p_W - x.p_W).norm() < 2.0 * p_.avoidance.caution_radius_m &&
        !exempt(h.vehicle_id, h.role, h.slot_id, h.has_slot, h.formation_error_norm_m, h.tube.c_m))
      blind = true;
  out->avoidance = avoider_.step(st->id, x.p_W, x.v_W, ws->watched, k, p_.control_dt_s, &st->avoidance,
                                 p_.controller.delay_compensation);
  // The dodge: a reference shift driven by the avoidance acceleration and pulled back to
  // zero by a critically damped spring, d'' = a - w^2 d - 2 w d'. Without the spring while
  // avoiding, a dense crossing (always some neighbour closing within the caution radius)
  // summed its dodges into metres and the vehicle wandered from its slot for the flight.
  // Against a threat known only from a stale sample the shift holds until the encounter is
  // over (d'' = a): pulled back early, the swap through the leader on 500 ms links came
  // close enough for the filter to brake against reach sets, and jammed.
  const double dt = p_.control_dt_s, w = p_.avoidance.return_rate_per_s;
  const bool hold = out->avoidance.threats > 0 && out->avoidance.stalest_s > kDodgeSpringMaxAge_s;
  const Eigen::Vector2d spring = hold ? Eigen::Vector2d::Zero() : Eigen::Vector2d(w * w * st->dodge_m + 2.0 * w * st->dodge_mps);
  st->dodge_mps += (out->avoidance.accel_mps2 - spring) * dt;
  st->dodge_m += st->dodge_mps * dt;
  // The return ends within a millimetre: a vehicle dodging is off its plan, and the
  // exponential tail would keep it off for half a minute after a dodge of 0.5 m.
  if (out->avoidance.threats == 0 && st->dodge_m.norm() < kDodgeOver_m && st->dodge_mps.norm() < kDodgeOver_m) {
    st->dodge_m.setZero();
    st->dodge_mps.setZero();
  }
  return blind;
}

double FormationController::slot_gap_m(const FlownSlot& a, const FlownSlot& b, double t) const {
  // Each slot's offsets in every pattern, looked up once (the leader's origin: none).
  auto slots = [&](const FlownSlot& s) -> const std::vector<Eigen::Vector3d>& {
    static const std::vector<Eigen::Vector3d> origin;
    if (s.role == Role::Leader && s.slot_id < 0) return origin;
    return p_.schedule.slots(s.slot_id >= 0 ? s.slot_id : s.id);
  };
  const std::vector<Eigen::Vector3d>&sa = slots(a), &sb = slots(b);
  const double horizon = p_.controller.horizon_steps * p_.control_dt_s;
  const int samples = p_.schedule.fixed_over(t, t + horizon) ? 0 : 10;
  double gap = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= samples; ++i) {
    const double when = t + horizon * i / 10.0;
    gap = std::min(gap, (p_.schedule.blend(sa, when) - p_.schedule.blend(sb, when)).norm());
  }
  return gap;
}

void FormationController::publish_state(std::int64_t k, double t, const plant::QuadrotorState& x, ControllerState* st,
                                        const ControllerWorkspace& ws, ControllerOutput* out) const {
  VehicleStateMsg& msg = out->state;
  // The vehicle publishes what it knows of itself: the state it was given.
  const AttitudeCommand& cmd = out->command;
  const plant::Euler e = plant::euler_from_quaternion(x.q_WB);
  msg.vehicle_id = st->id;
  msg.role = st->role;
  msg.term = st->view.term;
  msg.leader_lost = st->leader_lost;
  const int leader_at = heard_index(*st, st->view.leader);  // what it measured, compensating or not
  msg.link_latency_s = st->role == Role::Leader || leader_at < 0
                           ? 0.0
                           : st->ref_links[static_cast<size_t>(leader_at)].tolerance_s();
  msg.step = k;
  msg.t_s = t;
  msg.sequence = ++st->state_sequence;
  msg.p_W = x.p_W;
  msg.v_W = x.v_W;
  msg.euler_rad = Eigen::Vector3d(e.roll_rad, e.pitch_rad, e.yaw_rad);
  msg.thrust_tilt = thrust_tilt(msg.euler_rad);
  msg.w_B = x.w_B;
  msg.thrust_N = collective_thrust(x, cmd.accel_z_mps2, p_.vehicle);
  msg.attitude_cmd_rad = Eigen::Vector3d(cmd.attitude.roll_rad, cmd.attitude.pitch_rad, cmd.attitude.yaw_rad);
  msg.accel_z_cmd_mps2 = cmd.accel_z_mps2;
  msg.avoiding_id = out->avoidance.against;
  msg.avoid_accel_mps2 = out->avoidance.accel_mps2;
  msg.safety = p_.safety.enabled ? out->safety.state : SafetyState::Off;
  msg.safety_accel_mps2 = out->safety.change_mps2;
  msg.safety_stalest_s = out->safety.stalest_s;
  msg.safety_beyond = out->safety.beyond;
  // On its plan: tracking its slot (or its path), or flying its last reference on (which is
  // the leader's prediction); no dodge, no escape. The filter may act while the vehicle
  // stays inside the tubes it published (plan_tube.hpp checks that).
  // Before the path starts the formation is at rest, and a follower hovering (its first
  // references not yet usable) holds its slot by staying where the scenario started it.
  const bool waiting =
      st->role == Role::Follower && msg.mode == Mode::Hover && st->starts_on_slot && t < p_.path.start_s;
  const bool on_plan = p_.safety.enabled && p_.safety.intent && ((msg.mode != Mode::Hover && msg.has_slot) || waiting) &&
                       out->avoidance.threats == 0 && st->dodge_m.isZero() && st->safety.escape_from < 0;
  const double error_m = waiting ? (x.p_W - st->start_W).norm() : msg.formation_error_m.norm();
  const Tube tube = st->tube.step(error_m, waiting ? x.v_W.norm() : ws.error_rate_mps, on_plan, ws.tube_budget_m);
  msg.plan_tube_m = tube.c_m;
  msg.plan_tube_rate_mps = tube.c_mps;
  // Its motion, while it flies its plan where the formation affords it room (a slot that
  // crosses none other within the horizon: pushed by no holder, it can keep a promise).
  // Hovering before the path it has no reference ahead to promise by.
  const Promise promise =
      st->promise.step(x.v_W, ws.deviation_mps, ws.ref_accel_mps2, on_plan && !waiting && ws.tube_budget_m > 0.0);
  msg.promise_dv_mps = promise.dv_mps;
  msg.promise_dv_rate_mps2 = promise.dv_rate_mps2;
  st->listen_at_W = x.p_W;
  st->last_step = k;
  st->mode = msg.mode;
  st->has_slot = msg.has_slot;
  st->formation_error_m = msg.formation_error_m.norm();
}

void FormationController::assign_slots(std::int64_t k, ControllerState* st) const {
  // Rows: every other vehicle at its last heard position; columns: the pattern's slots but
  // the new leader's own, and the origin (the old leader's place: the scenario leader's
  // id, whose offset is zero), around where the old leader is meant to be now.
  const double t = static_cast<double>(k) * p_.control_dt_s;
  const PathSample p = path_.at(t);
  const Eigen::Vector3d L(p.p_W.x(), p.p_W.y(), altitude_.at(t).z_m);
  std::vector<int> slots;
  for (int f : p_.follower_ids)
    if (f != st->rebase_slot) slots.push_back(f);
  slots.push_back(p_.leader_id);
  std::vector<int> rows;
  for (const HeardState& h : st->heard)
    if (h.vehicle_id != st->id) rows.push_back(h.vehicle_id);
  if (rows.size() > slots.size()) rows.resize(slots.size());
  Eigen::MatrixXd cost(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(slots.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    const Eigen::Vector3d& at = std::find_if(st->heard.begin(), st->heard.end(), [&](const HeardState& h) {
                                  return h.vehicle_id == rows[r];
                                })->p_W;
    for (size_t c = 0; c < slots.size(); ++c)
      cost(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
          (at - formation_point(L, p.tangent_W, p_.schedule.offset(slots[c], t))).norm();
  }
  const std::vector<int> col = min_cost_assignment(cost);
  st->slots.clear();
  for (size_t r = 0; r < rows.size(); ++r) st->slots.emplace_back(rows[r], slots[static_cast<size_t>(col[r])]);
  ++st->slot_version;
}

namespace {
/// The world acceleration of a thrust along the tilt (tau_x, tau_y, 1) that climbs at a_z
/// (attitude.hpp: a_xy = (g + a_z) tau).
Eigen::Vector3d thrust_accel(const Eigen::Vector2d& tilt, double a_z, double g) {
  return Eigen::Vector3d((g + a_z) * tilt.x(), (g + a_z) * tilt.y(), a_z);
}
}  // namespace

void FormationController::observe_neighbours(std::int64_t k, const Estimate& own, ControllerState* st,
                                             ControllerWorkspace* ws) const {
  const double g = p_.vehicle.gravity_mps2, dt = p_.control_dt_s;
  const Eigen::Vector3d drag = p_.vehicle.linear_drag_kgps / p_.vehicle.mass_kg;
  auto priority = [](int id, Role r) { return r == Role::Leader ? -1 : id; };
  const plant::QuadrotorState& x = own.x;
  SafetySelf& self = ws->self;
  self.id = st->id;
  self.priority = priority(st->id, st->role);
  self.p_W = x.p_W;
  self.v_W = x.v_W;
  // What it flies: the thrust of its present tilt and last vertical command, the drag, and
  // the estimated disturbance (which the other vehicles nearby are taken to share).
  self.offset_W = own.accel_disturbance_W - drag.cwiseProduct(x.v_W);
  self.a_W = thrust_accel(world_tilt(x).tilt, st->accel_z_cmd_mps2, g) + self.offset_W;
  const Tube& own_tube = st->tube.last();
  self.holds_plan = own_tube.holds();
  self.settled = self.holds_plan && st->tube.settled();
  self.promising = st->promise.last().holds();
  self.broken = st->promise.check(x.v_W);
  const FlownSlot mine = FlownSlot::of(*st);
  const double t = static_cast<double>(k) * dt;
  ws->neighbours.clear();
  // The budget: half the least slack of the slots' gaps beyond the radius, at most the radius.
  double budget = p_.safety.radius_m;
  // Listening within a radius, a vehicle that cannot come within the filter's range in its
  // prediction (safety_far_ below) is not handed to it, at the cost of one distance each:
  // the far witnesses.
  const double reach = safety_far_.reach_m + x.v_W.norm() * safety_.bounds().lag_s;
  for (const HeardState& h : st->heard) {
    if (h.vehicle_id == st->id) continue;
    if (p_.listening() && (h.p_W - x.p_W).norm() - h.v_W.norm() * safety_far_.horizon_s > reach) continue;
    const double age_s = static_cast<double>(k - h.step) * dt;
    // Silent this long, its last sample says nothing of where it is (docs/avoidance.md,
    // "A silent vehicle").
    if (age_s > p_.safety.forget_after_s + 1e-9) continue;
    SafetyNeighbour n;
    n.id = h.vehicle_id;
    n.priority = priority(h.vehicle_id, h.role);
    n.p_W = h.p_W;
    n.v_W = h.v_W;
    n.a_W = thrust_accel(h.thrust_tilt, h.accel_z_cmd_mps2, g) + own.accel_disturbance_W - drag.cwiseProduct(h.v_W);
    n.age_s = age_s;
    // It takes its half while it filters and is heard; otherwise this vehicle takes the whole.
    n.cooperative = h.safety != SafetyState::Off &&
                    age_s <= p_.controller.state_timeout_s + tolerance_s(*st, h.vehicle_id, TopicClass::States) + 1e-9;
    // Its plan is relied on while its sample is young enough and it filters (it takes the
    // whole of a constraint when it leaves its plan).
    n.known = h.safety != SafetyState::Off && age_s <= p_.safety.intent_max_age_s + 1e-9;
    n.squeezed = h.safety == SafetyState::Fallback;
    n.holds_plan = n.known && h.tube.holds();
    if (p_.safety.intent) {
      if (n.known) n.promise = h.promise;
      const double gap = slot_gap_m(mine, FlownSlot{h.vehicle_id, h.role, h.slot_id}, t);
      budget = std::min(budget, 0.5 * (gap - p_.safety.radius_m));
      if (n.holds_plan && self.holds_plan) n.plan_gap_m = gap - own_tube.at(dt) - h.tube.at(age_s);
    }
    ws->neighbours.push_back(n);
  }
  ws->tube_budget_m = std::max(0.0, budget);
}

double FormationController::tolerance_s(const ControllerState& st, int from, TopicClass c) const {
  const int i = heard_index(st, from);
  if (!p_.controller.delay_compensation || i < 0) return 0.0;
  return (c == TopicClass::States ? st.state_links : st.ref_links)[static_cast<size_t>(i)].tolerance_s();
}

void FormationController::fill_ring(std::int64_t k, int rebase_slot, ControllerWorkspace* ws) const {
  const std::int64_t n = static_cast<std::int64_t>(ws->ring_step.size());
  if (ws->ring_rebase != rebase_slot) {  // a new leader re-based on its slot: recompute
    std::fill(ws->ring_step.begin(), ws->ring_step.end(), -1);
    ws->ring_rebase = rebase_slot;
  }
  const double dt = p_.control_dt_s;
  for (std::int64_t s = k, i = k % n; s <= k + n - 1; ++s, i = i + 1 == n ? 0 : i + 1) {
    if (ws->ring_step[static_cast<size_t>(i)] == s) continue;
    const double t = static_cast<double>(s) * dt;
    const PathSample p = path_.at(t);
    const AltitudeSample a = altitude_.at(t);
    Eigen::Vector3d pos(p.p_W.x(), p.p_W.y(), a.z_m), vel(p.v_W.x(), p.v_W.y(), a.vz_mps);
    if (rebase_slot >= 0) {
      // Re-based on the new leader's slot: the path point plus that slot, rotated with the
      // path's heading (whose rate gives the slot's own velocity).
      const Eigen::Vector3d o = p_.schedule.offset(rebase_slot, t);
      const Eigen::Vector3d rel = formation_point(Eigen::Vector3d::Zero(), p.tangent_W, o);
      const Eigen::Vector2d ta = path_.at(t - dt).tangent_W, tb = path_.at(t + dt).tangent_W;
      const double psi_dot = std::atan2(ta.x() * tb.y() - ta.y() * tb.x(), ta.dot(tb)) / (2.0 * dt);
      pos += rel;
      vel += Eigen::Vector3d(-psi_dot * rel.y(), psi_dot * rel.x(), 0.0);
    }
    for (const std::int64_t c : {i, i + n}) {
      ws->ring_x.col(c) = Eigen::Vector2d(pos.x(), vel.x());
      ws->ring_y.col(c) = Eigen::Vector2d(pos.y(), vel.y());
      ws->ring_z.col(c) = Eigen::Vector2d(pos.z(), vel.z());
      ws->ring_t[static_cast<size_t>(c)] = p.tangent_W;
    }
    ws->ring_step[static_cast<size_t>(i)] = s;
  }
}

void FormationController::lead(std::int64_t k, const plant::QuadrotorState& x, const Eigen::Vector3d& d,
                               ControllerState* st,
                               ControllerWorkspace* ws, ControllerOutput* out) const {
  const int Np = p_.controller.horizon_steps;
  const double dt = p_.control_dt_s, t = static_cast<double>(k) * dt;
  if (ws->references_of != st->id || ws->references_version != st->slot_version) {
    // Laid out once per leader and slot assignment (allocates only then): the scenario's
    // followers in their own slots, or after a takeover every other vehicle in its slot.
    out->references.clear();
    auto add = [&](int f, int slot) {
      FormationRefMsg r;
      r.follower_id = f;
      r.leader_id = st->id;
      r.slot_id = slot;
      r.dt_s = dt;
      out->references.push_back(r);
    };
    if (st->slots.empty()) {
      for (int f : p_.follower_ids)
        if (f != st->id) add(f, f);
    } else {
      for (const auto& [f, slot] : st->slots) add(f, slot);
    }
    ws->references_of = st->id;
    ws->references_version = st->slot_version;
  }
  fill_ring(k, st->rebase_slot, ws);
  const Eigen::Index o = k % static_cast<Eigen::Index>(ws->ring_step.size());  // column of step k
  out->state.mode = Mode::Tracking;
  out->state.formation_error_m.setZero();
  ws->error_rate_mps = 0.0;
  ws->deviation_mps = (x.v_W - Eigen::Vector3d(ws->ring_x(1, o), ws->ring_y(1, o), ws->ring_z(1, o))).norm();
  out->state.has_slot = true;
  out->state.slot_id = st->rebase_slot;  // the judge re-bases the pattern on it
  track(PreviewView(ws->ring_x.col(o + 1).data(), 2, Np), PreviewView(ws->ring_y.col(o + 1).data(), 2, Np),
        PreviewView(ws->ring_z.col(o + 1).data(), 2, Np), true, x, d, st, ws, out);

  // Leader's trajectory over the horizon -> every follower's desired trajectory.
  LeaderTrajectory& traj = ws->traj;
  traj.set(0, x.p_W, x.v_W);
  for (int j = 0; j <= Np; ++j)
    ws->tangents[static_cast<size_t>(j)] =
        p_.controller.heading_from_velocity
            ? formation_tangent(Eigen::Vector2d(traj.x(1, j), traj.y(1, j)), ws->ring_t[static_cast<size_t>(o + j)],
                                p_.controller.tangent_min_speed_mps)
            : ws->ring_t[static_cast<size_t>(o + j)];
  generate_references(traj, ws->tangents, t, dt, p_.schedule, &out->references, &ws->references, st->rebase_slot);
  ++st->ref_sequence;
  for (FormationRefMsg& r : out->references) {
    r.term = st->view.term;
    r.issue_step = k;
    r.issue_t_s = t;
    r.sequence = st->ref_sequence;
  }
  // The same inputs, once, for the trajectory mode (reference_from makes the same values).
  LeaderTrajectoryMsg& m = out->trajectory;
  m.leader_id = st->id;
  m.issue_step = k;
  m.issue_t_s = t;
  m.dt_s = dt;
  m.sequence = st->ref_sequence;
  m.term = st->view.term;
  m.rebase_slot = st->rebase_slot;
  m.p_W.resize(static_cast<size_t>(Np + 1));
  m.v_W.resize(static_cast<size_t>(Np + 1));
  for (int j = 0; j <= Np; ++j) {
    m.p_W[static_cast<size_t>(j)] = Eigen::Vector3d(traj.x(0, j), traj.y(0, j), traj.z(0, j));
    m.v_W[static_cast<size_t>(j)] = Eigen::Vector3d(traj.x(1, j), traj.y(1, j), traj.z(1, j));
  }
  m.tangent_W = ws->tangents;  // same size every step: no allocation after the first
  m.slots = st->slots;
  // What the followers will hold: the horizons through their knots, whatever carries them.
  if (const int K = p_.controller.reference_knot_steps; K > 1) {
    for (FormationRefMsg& r : out->references) through_knots(K, &r);
    through_knots(K, &m);
  }
}

void FormationController::follow(std::int64_t k, const plant::QuadrotorState& x, const Eigen::Vector3d& d,
                                 const Inbox& inbox, bool blind,
                                 ControllerState* st, ControllerWorkspace* ws, ControllerOutput* out) const {
  const int Np = p_.controller.horizon_steps;
  const double dt = p_.control_dt_s;
  const FormationRefMsg* ref = inbox.reference;
  // A reference of a superseded leader (leadership.hpp) is the last horizon to hold on
  // until the new leader's first one arrives; one issued after the change is a stale
  // leader's and is never flown.
  if (ref && (ref->term < st->view.term || (ref->term == st->view.term && ref->leader_id != st->view.leader)) &&
      ref->issue_step >= st->view_since_step)
    ref = nullptr;
  out->state.slot_id = ref ? ref->slot_id : -1;
  if (ref) st->flown_slot = ref->slot_id >= 0 ? ref->slot_id : st->id;
  // Ages are judged beyond the margin measured on the link.
  const double age_s =
      ref ? static_cast<double>(k - ref->issue_step) * dt - tolerance_s(*st, ref->leader_id, TopicClass::References)
          : 1e300;
  Mode mode = Mode::Tracking;
  if (!ref || ref->p_W.empty() || age_s > p_.controller.hover_timeout_s || blind) {
    mode = Mode::Hover;
  } else if (age_s > p_.controller.reference_timeout_s + 1e-9) {
    mode = Mode::Extrapolating;
  }
  out->state.consensus_m.setZero();
  ws->error_rate_mps = 0.0;
  ws->deviation_mps = 0.0;
  if (mode == Mode::Hover) {
    if (!st->hovering) st->hover_point_W = x.p_W;
    st->hovering = true;
    const Eigen::Vector3d& h = st->hover_point_W;
    for (int m = 0; m < Np; ++m) {
      ws->refs_x.col(m) << h.x(), 0.0;
      ws->refs_y.col(m) << h.y(), 0.0;
      ws->refs_z.col(m) << h.z(), 0.0;
    }
    // Still measured against the slot when there is a reference (neighbours rely on it).
    out->state.has_slot = ref && !ref->p_W.empty();
    out->state.formation_error_m.setZero();
    if (out->state.has_slot) {
      Eigen::Vector3d p, v;
      ref->sample(k, &p, &v);
      out->state.formation_error_m = x.p_W - p;
    }
  } else {
    st->hovering = false;
    out->state.has_slot = true;
    Eigen::Vector3d p, v;
    ref->sample(k, &p, &v);
    const Eigen::Vector3d e = x.p_W - p;
    out->state.formation_error_m = e;
    ws->error_rate_mps = (x.v_W - v).norm();
    ws->deviation_mps = ws->error_rate_mps;
    const double scale = out->avoidance.threats > 0 ? p_.avoidance.consensus_scale : 1.0;  // scheduled while avoiding
    const Eigen::Vector2d c = scale * consensus_correction(st->id, e.head<2>(), x.p_W, inbox, p_.controller.consensus);
    out->state.consensus_m = c;
    for (int m = 0; m < Np; ++m) {
      ref->sample(k + m + 1, &p, &v);
      ws->refs_x.col(m) << p.x() + c.x(), v.x();
      ws->refs_y.col(m) << p.y() + c.y(), v.y();
      ws->refs_z.col(m) << p.z(), v.z();
    }
  }
  out->state.mode = mode;
  track(PreviewView(ws->refs_x.data(), 2, Np), PreviewView(ws->refs_y.data(), 2, Np),
        PreviewView(ws->refs_z.data(), 2, Np), false, x, d, st, ws, out);
}

void FormationController::track(const PreviewView& rx, const PreviewView& ry, const PreviewView& rz, bool predict,
                                const plant::QuadrotorState& x, const Eigen::Vector3d& d, ControllerState* st,
                                ControllerWorkspace* ws, ControllerOutput* out) const {
  const WorldTilt wt = world_tilt(x);
  Eigen::Vector2d tilt = st->tilt_cmd;
  const double* R[2] = {rx.data(), ry.data()};  // each axis's preview, stacked y(k+1..k+Np)
  if (!st->dodge_m.isZero() || !st->dodge_mps.isZero()) {
    // The reference moves with the dodge, so the MPC tracks the avoidance instead of
    // fighting it (docs/avoidance.md); previewed at constant rate.
    ws->refs_x = rx;  // the leader's previews are its ring's; a follower's are these already
    ws->refs_y = ry;
    for (Eigen::Index m = 0; m < ws->refs_x.cols(); ++m) {
      const Eigen::Vector2d shift = st->dodge_m + st->dodge_mps * (static_cast<double>(m + 1) * p_.control_dt_s);
      ws->refs_x.col(m) += Eigen::Vector2d(shift.x(), st->dodge_mps.x());
      ws->refs_y.col(m) += Eigen::Vector2d(shift.y(), st->dodge_mps.y());
    }
    R[0] = ws->refs_x.data();
    R[1] = ws->refs_y.data();
  }
  // The largest acceleration of the reference ahead (each preview column is [p v]), for
  // the motion promise alone.
  if (p_.safety.enabled && p_.safety.intent) {
    double a2 = 0.0;
    for (Eigen::Index m = 0; m + 1 < rx.cols(); ++m) {
      const double dvx = R[0][2 * m + 3] - R[0][2 * m + 1], dvy = R[1][2 * m + 3] - R[1][2 * m + 1],
                   dvz = rz(1, m + 1) - rz(1, m);
      a2 = std::max(a2, dvx * dvx + dvy * dvy + dvz * dvz);
    }
    ws->ref_accel_mps2 = std::sqrt(a2) / p_.control_dt_s;
  }
  for (int a = 0; a < 2; ++a) {
    const Eigen::Vector4d xm(x.p_W(a), x.v_W(a), wt.tilt(a), wt.rate_per_s(a));
    if (!st->have_prev) st->xm_prev[a] = xm;
    horizontal_.augment(xm, st->xm_prev[a], &ws->xa);
    st->xm_prev[a] = xm;
    const Eigen::Map<const Eigen::VectorXd> rs(R[a], rx.size());
    if (predict) {
      horizontal_.moves(ws->xa, rs, &ws->dU);
      ws->Xa.col(a) = ws->xa;
      ws->dUa.col(a) = ws->dU;
    } else {
      horizontal_.first_move(ws->xa, rs, &ws->dU);
    }
    tilt(a) += ws->dU(0);
  }
  LeaderTrajectory& traj = ws->traj;
  if (predict) {
    horizontal_.predict(ws->Xa, ws->dUa, &ws->Y);  // both axes at once
    Eigen::Map<Eigen::VectorXd>(traj.x.col(1).data(), ws->Y.rows()) = ws->Y.col(0);  // the same layout, stacked
    Eigen::Map<Eigen::VectorXd>(traj.y.col(1).data(), ws->Y.rows()) = ws->Y.col(1);
  }
  st->have_prev = true;
  // The disturbance's feedforward tilt (a_xy = g tau) joins the MPC's command inside the
  // tilt limit; the MPC's own command is what remains of the limited sum (no wind-up).
  const double g = p_.vehicle.gravity_mps2, limit = p_.controller.attitude.tilt_limit_rad;
  const Eigen::Vector2d ff = -d.head<2>() / g;
  st->tilt_cmd = limit_tilt(tilt + ff, limit) - ff;

  const Eigen::Vector2d xz(x.p_W.z(), x.v_W.z());
  AttitudeCommand& cmd = out->command;
  cmd.accel_z_mps2 = vertical_.control(xz, rz, &ws->lqt, predict ? &ws->z_pred : nullptr) - d.z();
  if (predict) traj.z.rightCols(ws->z_pred.cols()) = ws->z_pred;
  // Avoidance enters the pitch/roll module as a tilt offset (a_xy = g tau), the sum within
  // the tilt limit; the MPC keeps its own command sequence in tilt_cmd.
  const AvoidanceCommand& av = out->avoidance;
  Eigen::Vector2d tilt_out =
      av.threats > 0 ? limit_tilt(st->tilt_cmd + ff + av.accel_mps2 / g, limit) : Eigen::Vector2d(st->tilt_cmd + ff);
  out->safety = SafetyOutcome{};
  if (p_.safety.enabled) {
    const Eigen::Vector3d u_hat = thrust_accel(tilt_out, cmd.accel_z_mps2, g);
    out->safety = safety_.filter(ws->self, u_hat, ws->neighbours, &st->safety);
    if (out->safety.state != SafetyState::Idle) {
      const Eigen::Vector3d& u = out->safety.accel_mps2;
      cmd.accel_z_mps2 = u.z();
      const Eigen::Vector2d tilt_safe = limit_tilt(u.head<2>() / std::max(g + u.z(), 0.1 * g), limit);
      st->tilt_cmd += tilt_safe - tilt_out;  // the MPC continues from what is flown
      tilt_out = tilt_safe;
    }
  }
  st->accel_z_cmd_mps2 = cmd.accel_z_mps2;
  cmd.attitude = tilt_to_attitude(tilt_out, st->yaw_hold_rad);
}

}  // namespace skein
