#include "skein/control/avoidance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace skein {
namespace {
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

void AvoidanceParams::validate() const {
  auto positive = [](double v, const char* key) {
    if (!std::isfinite(v) || v <= 0) throw std::invalid_argument(std::string("avoidance.") + key + ": must be positive");
  };
  positive(safe_radius_m, "safe_radius_m");
  positive(caution_radius_m, "caution_radius_m");
  positive(gain, "gain");
  positive(min_time_to_go_s, "min_time_to_go_s");
  if (!std::isfinite(tie_angle_rad) || tie_angle_rad < 0 || tie_angle_rad > M_PI / 4)
    throw std::invalid_argument("avoidance.tie_angle_deg: must be in [0, 45]");
  positive(return_rate_per_s, "return_rate_per_s");
  positive(blind_after_s, "blind_after_s");
  if (!std::isfinite(margin) || margin < 1) throw std::invalid_argument("avoidance.margin: must be >= 1");
  if (caution_radius_m <= safe_radius_m)
    throw std::invalid_argument("avoidance.caution_radius_m: must exceed safe_radius_m");
  if (!std::isfinite(consensus_scale) || consensus_scale < 0 || consensus_scale > 1)
    throw std::invalid_argument("avoidance.consensus_scale: must be in [0, 1]");
}

Encounter assess(const Eigen::Vector2d& p_i, const Eigen::Vector2d& v_i, const Eigen::Vector2d& p_j,
                 const Eigen::Vector2d& v_j, const AvoidanceParams& p) {
  Encounter e;
  e.los_m = p_j - p_i;
  e.range_m = e.los_m.norm();
  e.rel_vel_mps = v_i - v_j;
  if (e.range_m <= 0.0) {  // coincident: no line of sight; the worst case
    e.cone_half_angle_rad = M_PI / 2;
    e.warning = true;
    e.time_to_closest_s = 0.0;
    return e;
  }
  const Eigen::Vector2d u = e.los_m / e.range_m;
  const double speed = e.rel_vel_mps.norm();
  e.closing_mps = e.rel_vel_mps.dot(u);
  e.lambda_rad = speed > 0 ? std::atan2(cross(u, e.rel_vel_mps), e.closing_mps) : 0.0;
  e.miss_m = speed > 0 ? e.range_m * std::abs(std::sin(e.lambda_rad)) : e.range_m;
  if (e.closing_mps > 0) e.time_to_closest_s = e.range_m * e.closing_mps / (speed * speed);
  e.cone_half_angle_rad = std::asin(std::min(1.0, p.safe_radius_m / e.range_m));
  e.warning = e.range_m <= p.caution_radius_m && e.closing_mps > 0 && e.miss_m < p.safe_radius_m;
  return e;
}

AvoidanceCase classify(const Encounter& e, const AvoidanceParams& p) {
  AvoidanceCase c;
  const double ang = std::atan2(e.los_m.y(), e.los_m.x());  // (-pi, pi]
  c.los_quadrant = ang >= 0 ? (ang < M_PI / 2 ? 1 : 2) : (ang < -M_PI / 2 ? 3 : 4);
  c.side = std::abs(e.lambda_rad) <= p.tie_angle_rad ? 0 : (e.lambda_rad > 0 ? 1 : -1);
  c.sign = c.side == 0 ? -1 : c.side;  // the tie turns right of the own LOS
  return c;
}

Eigen::Vector2d avoidance_accel(const Encounter& e, int sign, const AvoidanceParams& p, double a_max) {
  if (e.range_m <= 0.0) return Eigen::Vector2d(0.0, -a_max);  // coincident: a fixed direction
  const Eigen::Vector2d u = e.los_m / e.range_m;
  const Eigen::Vector2d left(-u.y(), u.x());  // e3 x r^
  double m = a_max;
  if (e.range_m > p.safe_radius_m) {
    if (e.closing_mps <= 0) return Eigen::Vector2d::Zero();
    const double beta_m = std::asin(std::min(1.0, p.margin * p.safe_radius_m / e.range_m));
    const double dv = e.closing_mps * (std::tan(std::min(beta_m, 1.5)) - std::tan(std::abs(e.lambda_rad)));
    const double t_go = std::max((e.range_m - p.safe_radius_m) / e.closing_mps, p.min_time_to_go_s);
    m = std::min(a_max, p.gain * std::max(0.0, dv) / t_go);
  }
  return sign * m * left;
}

AvoidanceCommand CollisionAvoider::step(int self, const Eigen::Vector3d& p_i, const Eigen::Vector3d& v_i,
                                        const std::vector<const VehicleStateMsg*>& others, std::int64_t k,
                                        double dt_s, AvoidanceLatches* latches, bool propagate) const {
  using Latch = AvoidanceLatches::Latch;
  std::vector<Latch>& latched = latches->latched;
  std::vector<Latch>& next = latches->next;
  AvoidanceCommand out;
  double most_urgent = std::numeric_limits<double>::infinity();
  next.clear();
  for (const VehicleStateMsg* o : others) {
    if (o->vehicle_id == self) continue;
    const double age_s = propagate ? static_cast<double>(k - o->step) * dt_s : 0.0;
    const Eigen::Vector3d p_j = o->p_W + o->v_W * age_s;
    const AvoidanceParams& p = p_;
    const Encounter e = assess(p_i.head<2>(), v_i.head<2>(), p_j.head<2>(), o->v_W.head<2>(), p);
    const double dz = p_j.z() - p_i.z();
    const double t_ca = std::isfinite(e.time_to_closest_s) ? e.time_to_closest_s : 0.0;
    const double dz_ca = dz + (o->v_W.z() - v_i.z()) * t_ca;
    const bool level = std::abs(dz) < p.safe_radius_m;
    const auto was = std::find_if(latched.begin(), latched.end(), [&](const Latch& l) { return l.id == o->vehicle_id; });
    const bool warning = e.warning && std::hypot(e.miss_m, std::min(std::abs(dz), std::abs(dz_ca))) < p.safe_radius_m;
    const bool engaged =
        warning || (was != latched.end() && level && e.range_m <= p.caution_radius_m && e.closing_mps > 0);
    if (!engaged) continue;
    // The side chosen stands for the encounter while V keeps to it or lies head-on. Once V
    // is clearly on the other side of the line of sight the vehicle passes there: pushing
    // it back across would take it around the far side of the other, closing all the way.
    // Clearly: beyond the tie angle by more than the other's velocity may have turned V
    // since its sample (a_max times its age; on a slow link, never: a side chosen again
    // from a stale V sent pairs of a circle swap into each other). A side conformed to the
    // lower id's stands for the whole encounter.
    const AvoidanceCase now = classify(e, p);
    const double speed = e.rel_vel_mps.norm(), doubt = a_max_ * age_s;
    const bool crossed = now.side != 0 && doubt < speed &&
                         std::abs(e.lambda_rad) > p.tie_angle_rad + std::asin(doubt / speed);
    const bool keep = was != latched.end() && (was->conformed || !crossed || now.side == was->sign);
    const int sign = keep ? was->sign : now.sign;
    Eigen::Vector2d a = avoidance_accel(e, sign, p, a_max_);
    // The lower id's choice stands: conform when it dodges to the same side as we would.
    const bool conform = o->vehicle_id < self && o->avoiding_id == self && a.dot(o->avoid_accel_mps2) > 0;
    if (conform) a = -a;
    next.push_back(Latch{o->vehicle_id, conform ? -sign : sign, conform || (keep && was->conformed)});
    out.accel_mps2 += a;
    ++out.threats;
    out.stalest_s = std::max(out.stalest_s, age_s);
    if (e.time_to_closest_s < most_urgent || out.against < 0) {
      most_urgent = e.time_to_closest_s;
      out.against = o->vehicle_id;
    }
  }
  latched.swap(next);
  const double n = out.accel_mps2.norm();
  if (n > a_max_) out.accel_mps2 *= a_max_ / n;
  return out;
}

}  // namespace skein
