#include "skein/agent/vehicle.hpp"

#include <cmath>

namespace skein::agent {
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

Eigen::MatrixXd position_velocity_output() {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 4);
  C(0, 0) = 1.0;
  C(1, 1) = 1.0;
  return C;
}

}  // namespace

ControllerCache::ControllerCache(const Scenario& sc)
    : horizontal(plant::discretize_zoh(inner_loop_model(sc.vehicle, sc.controller.attitude),
                                       sc.control_dt_s),
                 position_velocity_output(), mpc_settings(sc.controller)),
      vertical(plant::discretize_zoh(vertical_model(sc.vehicle), sc.control_dt_s),
               Eigen::MatrixXd::Identity(2, 2), lqt_settings(sc.controller)) {}

Vehicle::Vehicle(const Scenario& sc, int id, std::shared_ptr<const ControllerCache> cache)
    : sc_(sc),
      id_(id),
      role_(sc.spec(id).role),
      cache_(cache ? std::move(cache) : std::make_shared<const ControllerCache>(sc)),
      path_(sc.path),
      altitude_(sc.altitude),
      schedule_(sc.schedule()),
      avoider_(sc.avoidance, sc.vehicle.gravity_mps2 * std::tan(sc.controller.attitude.tilt_limit_rad)),
      disturbance_([&] {
        plant::DisturbanceParams d = sc.disturbance;
        d.seed = d.seed * 1000003ull + static_cast<std::uint64_t>(id);  // one stream per vehicle
        return d;
      }()) {
  const VehicleSpec& spec = sc.spec(id);
  truth_ = plant::QuadrotorState::hover(sc.vehicle, spec.initial_position_m, spec.initial_yaw_rad);
  yaw_hold_rad_ = spec.initial_yaw_rad;
  cmd_.attitude.yaw_rad = yaw_hold_rad_;
  const int Np = sc.controller.horizon_steps;
  refs_x_.resize(2, Np);
  refs_y_.resize(2, Np);
  refs_z_.resize(2, Np);
  if (role_ == Role::Leader) {
    traj_.resize(Np + 1);
    pred_t_.resize(Np + 1);
    Xa_.resize(cache_->horizontal.augmented_states(), 2);
    dUa_.resize(sc.controller.control_moves, 2);
    const Eigen::Index n = Np + 1;
    ring_x_.resize(2, 2 * n);
    ring_y_.resize(2, 2 * n);
    ring_z_.resize(2, 2 * n);
    ring_t_.resize(static_cast<size_t>(2 * n));
    ring_step_.assign(static_cast<size_t>(n), -1);
    for (int f : sc.follower_ids()) {
      FormationRefMsg r;
      r.follower_id = f;
      r.leader_id = id;
      r.dt_s = sc.control_dt_s;
      refs_.push_back(r);
    }
  }
  msg_.vehicle_id = id;
  msg_.role = role_;
}

const VehicleStateMsg& Vehicle::control(std::int64_t k, const Inbox& inbox) {
  k_ = k;
  const double t = static_cast<double>(k) * sc_.control_dt_s;
  measured_ = disturbance_.measure(truth_);
  if (sc_.avoidance.enabled) {
    avoid_ = avoider_.step(id_, measured_.p_W.head<2>(), measured_.v_W.head<2>(), inbox.states, k, sc_.control_dt_s);
    // The dodge: the avoidance acceleration integrated into a reference shift while
    // avoiding, then returned to zero by a critically damped second-order law.
    const double dt = sc_.control_dt_s, w = sc_.avoidance.return_rate_per_s;
    dodge_v_ += (avoid_.threats > 0 ? avoid_.accel_mps2 : Eigen::Vector2d(-w * w * dodge_d_ - 2.0 * w * dodge_v_)) * dt;
    dodge_d_ += dodge_v_ * dt;
  }
  if (role_ == Role::Leader) {
    control_leader(t);
  } else {
    control_follower(k, inbox);
  }
  // The vehicle publishes what it knows of itself: its measured state.
  const plant::Euler e = plant::euler_from_quaternion(measured_.q_WB);
  msg_.step = k;
  msg_.t_s = t;
  msg_.sequence += 1;
  msg_.p_W = measured_.p_W;
  msg_.v_W = measured_.v_W;
  msg_.euler_rad = Eigen::Vector3d(e.roll_rad, e.pitch_rad, e.yaw_rad);
  msg_.w_B = measured_.w_B;
  msg_.thrust_N = collective_thrust(measured_, cmd_.accel_z_mps2, sc_.vehicle);
  msg_.attitude_cmd_rad =
      Eigen::Vector3d(cmd_.attitude.roll_rad, cmd_.attitude.pitch_rad, cmd_.attitude.yaw_rad);
  msg_.accel_z_cmd_mps2 = cmd_.accel_z_mps2;
  msg_.avoiding_id = avoid_.against;
  msg_.avoid_accel_mps2 = avoid_.accel_mps2;
  return msg_;
}

void Vehicle::fill_ring(std::int64_t k) {
  const std::int64_t n = static_cast<std::int64_t>(ring_step_.size());
  for (std::int64_t s = k, i = k % n; s <= k + n - 1; ++s, i = i + 1 == n ? 0 : i + 1) {
    if (ring_step_[static_cast<size_t>(i)] == s) continue;
    const double t = static_cast<double>(s) * sc_.control_dt_s;
    const PathSample p = path_.at(t);
    const AltitudeSample a = altitude_.at(t);
    for (const std::int64_t c : {i, i + n}) {
      ring_x_.col(c) = Eigen::Vector2d(p.p_W.x(), p.v_W.x());
      ring_y_.col(c) = Eigen::Vector2d(p.p_W.y(), p.v_W.y());
      ring_z_.col(c) = Eigen::Vector2d(a.z_m, a.vz_mps);
      ring_t_[static_cast<size_t>(c)] = p.tangent_W;
    }
    ring_step_[static_cast<size_t>(i)] = s;
  }
}

void Vehicle::control_leader(double t) {
  const int Np = sc_.controller.horizon_steps;
  fill_ring(k_);
  const Eigen::Index o = k_ % static_cast<Eigen::Index>(ring_step_.size());  // column of step k
  const double dt = sc_.control_dt_s;
  msg_.mode = Mode::Tracking;
  msg_.formation_error_m.setZero();
  track(PreviewView(ring_x_.col(o + 1).data(), 2, Np), PreviewView(ring_y_.col(o + 1).data(), 2, Np),
        PreviewView(ring_z_.col(o + 1).data(), 2, Np), true);

  // Leader's trajectory over the horizon -> every follower's desired trajectory.
  traj_.set(0, measured_.p_W, measured_.v_W);
  for (int j = 0; j <= Np; ++j)
    pred_t_[j] = formation_tangent(Eigen::Vector2d(traj_.x(1, j), traj_.y(1, j)),
                                   ring_t_[static_cast<size_t>(o + j)], sc_.controller.tangent_min_speed_mps);
  generate_references(traj_, pred_t_, t, dt, schedule_, &refs_);
  ++ref_seq_;
  for (FormationRefMsg& r : refs_) {
    r.issue_step = k_;
    r.issue_t_s = t;
    r.sequence = ref_seq_;
  }
}

void Vehicle::control_follower(std::int64_t k, const Inbox& inbox) {
  const int Np = sc_.controller.horizon_steps;
  const double dt = sc_.control_dt_s;
  const FormationRefMsg* ref = inbox.reference;
  const double age_s = ref ? static_cast<double>(k - ref->issue_step) * dt : 1e300;
  Mode mode = Mode::Tracking;
  if (!ref || ref->p_W.empty() || age_s > sc_.controller.hover_timeout_s) {
    mode = Mode::Hover;
  } else if (age_s > sc_.controller.reference_timeout_s) {
    mode = Mode::Extrapolating;
  }
  if (mode == Mode::Hover) {
    if (!hovering_) hover_point_ = measured_.p_W;
    hovering_ = true;
    for (int m = 0; m < Np; ++m) {
      refs_x_.col(m) << hover_point_.x(), 0.0;
      refs_y_.col(m) << hover_point_.y(), 0.0;
      refs_z_.col(m) << hover_point_.z(), 0.0;
    }
    msg_.formation_error_m.setZero();
  } else {
    hovering_ = false;
    Eigen::Vector3d p, v;
    ref->sample(k, &p, &v);
    const Eigen::Vector3d e = measured_.p_W - p;
    msg_.formation_error_m = e;
    const double scale = avoid_.threats > 0 ? sc_.avoidance.consensus_scale : 1.0;  // scheduled while avoiding
    const Eigen::Vector2d c = scale * consensus_correction(id_, e.head<2>(), inbox, sc_.controller.consensus);
    for (int m = 0; m < Np; ++m) {
      ref->sample(k + m + 1, &p, &v);
      refs_x_.col(m) << p.x() + c.x(), v.x();
      refs_y_.col(m) << p.y() + c.y(), v.y();
      refs_z_.col(m) << p.z(), v.z();
    }
  }
  msg_.mode = mode;
  track(PreviewView(refs_x_.data(), 2, Np), PreviewView(refs_y_.data(), 2, Np),
        PreviewView(refs_z_.data(), 2, Np), false);
}

void Vehicle::track(const PreviewView& rx, const PreviewView& ry, const PreviewView& rz, bool predict) {
  const IncrementalMpc& mpc = cache_->horizontal;
  const WorldTilt wt = world_tilt(measured_);
  Eigen::Vector2d tilt = tilt_cmd_;
  const double* R[2] = {rx.data(), ry.data()};  // each axis's preview, stacked y(k+1..k+Np)
  if (!dodge_d_.isZero() || !dodge_v_.isZero()) {
    // The reference moves with the dodge, so the MPC tracks the avoidance instead of
    // fighting it (docs/avoidance.md); previewed at constant rate.
    refs_x_ = rx;  // the leader's previews are its ring's; a follower's are these already
    refs_y_ = ry;
    for (Eigen::Index m = 0; m < refs_x_.cols(); ++m) {
      const Eigen::Vector2d d = dodge_d_ + dodge_v_ * (static_cast<double>(m + 1) * sc_.control_dt_s);
      refs_x_.col(m) += Eigen::Vector2d(d.x(), dodge_v_.x());
      refs_y_.col(m) += Eigen::Vector2d(d.y(), dodge_v_.y());
    }
    R[0] = refs_x_.data();
    R[1] = refs_y_.data();
  }
  for (int a = 0; a < 2; ++a) {
    const Eigen::Vector4d xm(measured_.p_W(a), measured_.v_W(a), wt.tilt(a), wt.rate_per_s(a));
    if (!have_prev_) xm_prev_[a] = xm;
    mpc.augment(xm, xm_prev_[a], &xa_);
    xm_prev_[a] = xm;
    const Eigen::Map<const Eigen::VectorXd> rs(R[a], rx.size());
    if (predict) {
      mpc.moves(xa_, rs, &dU_);
      Xa_.col(a) = xa_;
      dUa_.col(a) = dU_;
    } else {
      mpc.first_move(xa_, rs, &dU_);
    }
    tilt(a) += dU_(0);
  }
  if (predict) {
    mpc.predict(Xa_, dUa_, &Y_);  // both axes at once
    Eigen::Map<Eigen::VectorXd>(traj_.x.col(1).data(), Y_.rows()) = Y_.col(0);  // the same layout, stacked
    Eigen::Map<Eigen::VectorXd>(traj_.y.col(1).data(), Y_.rows()) = Y_.col(1);
  }
  have_prev_ = true;
  tilt_cmd_ = limit_tilt(tilt, sc_.controller.attitude.tilt_limit_rad);

  const Eigen::Vector2d xz(measured_.p_W.z(), measured_.v_W.z());
  cmd_.accel_z_mps2 = cache_->vertical.control(xz, rz, predict ? &z_pred_ : nullptr);
  if (predict) traj_.z.rightCols(z_pred_.cols()) = z_pred_;
  // Avoidance enters the pitch/roll module as a tilt offset (a_xy = g tau), the sum within
  // the tilt limit; the MPC keeps its own command sequence in tilt_cmd_.
  const Eigen::Vector2d tilt_out =
      avoid_.threats > 0 ? limit_tilt(tilt_cmd_ + avoid_.accel_mps2 / sc_.vehicle.gravity_mps2,
                                      sc_.controller.attitude.tilt_limit_rad)
                         : tilt_cmd_;
  cmd_.attitude = tilt_to_attitude(tilt_out, yaw_hold_rad_);
}

void Vehicle::advance() {
  const int n = sc_.plant_substeps();
  const double h = sc_.plant_dt_s;
  const double t0 = static_cast<double>(k_) * sc_.control_dt_s;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    plant::Environment env;
    env.wind_W = disturbance_.advance_wind(h);
    for (const ForceEvent& f : sc_.force_events)
      if (f.vehicle == id_ && t >= f.t_s && t < f.t_s + f.duration_s) env.force_W += f.force_W_N;
    const Eigen::Vector4d rotors = attitude_control(truth_, cmd_, sc_.controller.attitude, sc_.vehicle);
    truth_ = plant::step(truth_, rotors, sc_.vehicle, env, h);
  }
}

}  // namespace skein::agent
