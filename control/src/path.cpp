#include "skein/control/path.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace skein {

SmoothMove SmoothMove::plan(double distance, double cruise_speed, double accel) {
  if (!(distance >= 0) || !(cruise_speed > 0) || !(accel > 0))
    throw std::invalid_argument("SmoothMove: distance >= 0, speed > 0 and accel > 0 required");
  SmoothMove m;
  m.distance = distance;
  if (distance == 0.0) return m;
  double V = cruise_speed;
  double Ta = M_PI * V / (2 * accel);
  if (distance < V * Ta) {  // no room to reach cruise speed: V Ta = D with Ta = pi V / 2a
    V = std::sqrt(2 * accel * distance / M_PI);
    Ta = M_PI * V / (2 * accel);
  }
  m.speed = V;
  m.ramp_s = Ta;
  m.duration_s = 2 * Ta + (distance - V * Ta) / V;
  return m;
}

SmoothMove::Sample SmoothMove::at(double t) const {
  Sample out;
  if (distance == 0.0 || t <= 0) return out;
  if (t >= duration_s) {
    out.s = distance;
    return out;
  }
  const double V = speed, Ta = ramp_s, w = M_PI / Ta;
  const double t_down = duration_s - Ta;
  if (t < Ta) {
    out.s = 0.5 * V * (t - std::sin(w * t) / w);
    out.speed = 0.5 * V * (1 - std::cos(w * t));
    out.accel = 0.5 * V * w * std::sin(w * t);
  } else if (t <= t_down) {
    out.s = 0.5 * V * Ta + V * (t - Ta);
    out.speed = V;
  } else {
    const double r = duration_s - t;  // mirror of the ramp up
    out.s = distance - 0.5 * V * (r - std::sin(w * r) / w);
    out.speed = 0.5 * V * (1 - std::cos(w * r));
    out.accel = -0.5 * V * w * std::sin(w * r);
  }
  return out;
}

PathReference::PathReference(const PathParams& p) : start_s_(p.start_s) {
  const auto& W = p.waypoints_m;
  if (W.empty()) throw std::invalid_argument("path.waypoints_m: at least one waypoint required");
  start_ = W.front();
  heading_ = Eigen::Vector2d(std::cos(p.initial_heading_rad), std::sin(p.initial_heading_rad));
  pass_points_.push_back(W.front());
  const size_t n = W.size();
  for (size_t i = 0; i + 1 < n; ++i)
    if ((W[i + 1] - W[i]).norm() < 1e-9)
      throw std::invalid_argument("path.waypoints_m[" + std::to_string(i + 1) +
                                  "]: repeats the previous waypoint");
  // Tangent points of every corner: entry (on the incoming leg) and exit.
  std::vector<Eigen::Vector2d> entry(n), exit(n);
  std::vector<Piece> arcs(n);
  entry[0] = exit[0] = W[0];
  if (n > 1) entry[n - 1] = exit[n - 1] = W[n - 1];
  for (size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector2d d_in = (W[i] - W[i - 1]).normalized();
    const Eigen::Vector2d d_out = (W[i + 1] - W[i]).normalized();
    const double cross = d_in.x() * d_out.y() - d_in.y() * d_out.x();
    const double alpha = std::atan2(cross, d_in.dot(d_out));  // signed turn angle
    double R = i < p.turn_radius_m.size() && std::isfinite(p.turn_radius_m[i])
                   ? p.turn_radius_m[i] : p.default_turn_radius_m;
    if (std::abs(alpha) < 1e-9 || R <= 0) {
      entry[i] = exit[i] = W[i];
      pass_points_.push_back(W[i]);
      continue;
    }
    if (std::abs(alpha) > M_PI - 1e-3)
      throw std::invalid_argument("path.waypoints_m[" + std::to_string(i) +
                                  "]: a U-turn cannot be rounded; add a waypoint beside it");
    const double d = R * std::tan(std::abs(alpha) / 2);
    entry[i] = W[i] - d * d_in;
    exit[i] = W[i] + d * d_out;
    const Eigen::Vector2d left_in(-d_in.y(), d_in.x());
    Piece arc;
    arc.arc = true;
    arc.radius = R;
    arc.center = entry[i] + (alpha > 0 ? 1.0 : -1.0) * R * left_in;
    const Eigen::Vector2d r0 = entry[i] - arc.center;
    arc.start_angle = std::atan2(r0.y(), r0.x());
    arc.sweep = alpha;
    arc.length = R * std::abs(alpha);
    arcs[i] = arc;
    const Eigen::Vector2d bis = (W[i] - arc.center).normalized();
    pass_points_.push_back(arc.center + R * bis);
  }
  if (n > 1) pass_points_.push_back(W[n - 1]);
  double s = 0;
  for (size_t i = 0; i + 1 < n; ++i) {
    const double seg = (W[i + 1] - W[i]).norm();
    const double used = (W[i] - exit[i]).norm() + (entry[i + 1] - W[i + 1]).norm();
    if (used > seg + 1e-9)
      throw std::invalid_argument("path: the turns at waypoints " + std::to_string(i) + " and " +
                                  std::to_string(i + 1) +
                                  " overlap; lower turn_radius_m or move the waypoints apart");
    Piece line;
    line.a = exit[i];
    line.b = entry[i + 1];
    line.s0 = s;
    line.length = (line.b - line.a).norm();
    if (line.length > 1e-12) {
      pieces_.push_back(line);
      s += line.length;
    }
    if (i + 1 < n - 1 && arcs[i + 1].arc) {
      Piece arc = arcs[i + 1];
      arc.s0 = s;
      pieces_.push_back(arc);
      s += arc.length;
    }
  }
  length_ = s;
  if (n > 1) heading_ = (W[1] - W[0]).normalized();
  move_ = SmoothMove::plan(length_, p.cruise_speed_mps, p.accel_mps2);
}

void PathReference::sample_piece(const Piece& pc, double sl, PathSample* out) const {
  if (!pc.arc) {
    const Eigen::Vector2d t = (pc.b - pc.a) / pc.length;
    out->p_W = pc.a + sl * t;
    out->tangent_W = t;
    return;
  }
  const double dir = pc.sweep > 0 ? 1.0 : -1.0;
  const double ang = pc.start_angle + dir * sl / pc.radius;
  const Eigen::Vector2d r(std::cos(ang), std::sin(ang));
  out->p_W = pc.center + pc.radius * r;
  out->tangent_W = dir * Eigen::Vector2d(-r.y(), r.x());
  out->in_turn = true;
}

PathSample PathReference::at(double t_s) const {
  PathSample out;
  out.tangent_W = heading_;
  out.p_W = start_;
  if (pieces_.empty()) return out;
  const SmoothMove::Sample m = move_.at(t_s - start_s_);
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), m.s,
                             [](double s, const Piece& pc) { return s < pc.s0; });
  const Piece& pc = *std::prev(it == pieces_.begin() ? std::next(it) : it);
  sample_piece(pc, std::clamp(m.s - pc.s0, 0.0, pc.length), &out);
  out.v_W = m.speed * out.tangent_W;
  out.moving = m.speed > 0;
  out.cruising = m.speed > 0 && m.accel == 0.0;
  return out;
}

AltitudeProfile::AltitudeProfile(const AltitudeParams& p) : initial_(p.initial_m) {
  double t = p.start_s, z = p.initial_m;
  for (size_t i = 0; i < p.segments.size(); ++i) {
    const AltitudeSegment& a = p.segments[i];
    Seg s;
    s.t0 = t;
    s.z0 = z;
    if (a.hold) {
      s.move = SmoothMove{};
      s.move.duration_s = a.hold_s;
    } else {
      const double dz = a.target_m - z;
      s.dir = dz >= 0 ? 1.0 : -1.0;
      s.move = SmoothMove::plan(std::abs(dz), a.rate_mps, p.accel_mps2);
      z = a.target_m;
    }
    t += s.move.duration_s;
    segs_.push_back(s);
  }
  end_s_ = t;
}

AltitudeSample AltitudeProfile::at(double t_s) const {
  AltitudeSample out;
  out.z_m = initial_;
  for (const Seg& s : segs_) {
    if (t_s < s.t0) break;
    const SmoothMove::Sample m = s.move.at(t_s - s.t0);
    out.z_m = s.z0 + s.dir * m.s;
    out.vz_mps = s.dir * m.speed;
    out.holding = m.speed == 0.0;
  }
  return out;
}

}  // namespace skein
