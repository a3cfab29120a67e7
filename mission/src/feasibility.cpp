#include "skein/mission/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <limits>
#include "skein/control/formation.hpp"
#include "skein/control/path.hpp"

namespace skein {
namespace {

std::string num(double v) {
  std::ostringstream o;
  o.precision(3);
  o << v;
  return o.str();
}

double drag_per_kg(const Scenario& sc) {
  return std::max(sc.vehicle.linear_drag_kgps.x(), sc.vehicle.linear_drag_kgps.y()) / sc.vehicle.mass_kg;
}

Eigen::Vector2d heading(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const Eigen::Vector2d d = to - from;
  return d.norm() > 1e-9 ? Eigen::Vector2d(d / d.norm()) : Eigen::Vector2d::UnitX();
}

/// The highest ground speed along heading t with |v t - w| <= S (0 when not even that).
double speed_along(const Eigen::Vector2d& t, const Eigen::Vector2d& w, double S) {
  const double along = w.dot(t), across2 = w.squaredNorm() - along * along;
  return S * S >= across2 ? std::max(0.0, along + std::sqrt(S * S - across2)) : 0.0;
}

/// The acceleration the outer slot needs in a turn of radius R at speed v that starts on
/// heading t_in and sweeps `sweep` radians (> 0 counter-clockwise), in the wind it meets.
double turn_accel(const Scenario& sc, const FlightEnvelope& e, double v, double R, const Eigen::Vector2d& t_in,
                  double sweep) {
  const double k = drag_per_kg(sc), c = e.outer_slot_m, vo = v * (R + c) / R, ac = vo * vo / (R + c);
  const double psi0 = std::atan2(t_in.y(), t_in.x()), side = sweep >= 0 ? 1.0 : -1.0;
  double worst = 0.0;
  for (int j = 0; j <= 32; ++j) {
    const double psi = psi0 + sweep * j / 32.0;
    const Eigen::Vector2d t(std::cos(psi), std::sin(psi)), n(-side * std::sin(psi), side * std::cos(psi));
    worst = std::max(worst, (ac * n + k * (vo * t - e.mean_wind_W)).norm());
  }
  return worst + k * e.gust_mps;
}

}  // namespace

FlightEnvelope flight_envelope(const Scenario& sc) {
  FlightEnvelope e;
  const double g = sc.vehicle.gravity_mps2;
  double a = kTiltReserve * g * std::tan(sc.controller.attitude.tilt_limit_rad);
  const double t_max = 0.95 * sc.vehicle.max_thrust_N() / sc.vehicle.mass_kg;  // thrust per kg
  a = std::min(a, std::sqrt(std::max(0.0, t_max * t_max - g * g)));
  e.available_accel_mps2 = a;
  double top = sc.altitude.initial_m;
  for (const AltitudeSegment& s : sc.altitude.segments)
    if (!s.hold) top = std::max(top, s.target_m);
  for (double h : {sc.altitude.initial_m, top}) {
    const Eigen::Vector2d w = sc.atmosphere.mean_wind_W(h).head<2>();
    if (w.norm() > e.mean_wind_W.norm()) e.mean_wind_W = w;
  }
  double sigma = sc.atmosphere.gusts.sigma_mps;
  if (sc.atmosphere.turbulence.enabled) {
    const double su = plant::dryden_low_altitude(sc.atmosphere.turbulence.height_m, sc.atmosphere.turbulence.w20_mps).sigma_mps(0);
    sigma = std::hypot(sigma, su);
  }
  e.gust_mps = 2.0 * sigma;
  e.design_wind_mps = e.mean_wind_W.norm() + e.gust_mps;
  for (const Pattern& p : sc.patterns)
    for (const auto& [id, o] : p.offsets_m) e.outer_slot_m = std::max(e.outer_slot_m, o.head<2>().norm());
  // Each leg at the path's acceleration, in the wind along and across it.
  const double k = drag_per_kg(sc);
  const double S = (a - sc.path.accel_mps2) / k - e.gust_mps;  // the airspeed the tilt can hold
  const std::vector<Eigen::Vector2d>& wp = sc.path.waypoints_m;
  e.max_speed_mps = wp.size() < 2 ? std::max(0.0, S - e.mean_wind_W.norm()) : std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < wp.size(); ++i)
    e.max_speed_mps = std::min(e.max_speed_mps, S < 0 ? 0.0 : speed_along(heading(wp[i], wp[i + 1]), e.mean_wind_W, S));
  // Each turn's tightest radius at cruise: turn_accel falls with R; bisect on [c + 0.01, 1e5].
  const double v = sc.path.cruise_speed_mps;
  e.min_turn_radius_m.assign(wp.size(), 0.0);
  for (size_t i = 1; i + 1 < wp.size(); ++i) {
    const Eigen::Vector2d t_in = heading(wp[i - 1], wp[i]), t_out = heading(wp[i], wp[i + 1]);
    const double sweep = std::atan2(t_in.x() * t_out.y() - t_in.y() * t_out.x(), t_in.dot(t_out));
    double lo = 0.01, hi = 1e5;
    if (turn_accel(sc, e, v, hi, t_in, sweep) > a) {
      e.min_turn_radius_m[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      (turn_accel(sc, e, v, mid, t_in, sweep) > a ? lo : hi) = mid;
    }
    e.min_turn_radius_m[i] = hi;
  }
  return e;
}

void check_feasible(const Scenario& sc) {
  const FlightEnvelope e = flight_envelope(sc);
  // What the vehicle holds against is the wind and its tilt: say how to give it more room.
  const std::string air = " in " + num(e.design_wind_mps) + " m/s of design wind (mean + 2 sigma), tilt limit " +
                          num(sc.controller.attitude.tilt_limit_rad * 180.0 / M_PI) +
                          " deg; to fly it, change the value, raise controller.tilt_limit_deg or lower the wind "
                          "(atmosphere:; docs/feasibility.md)";
  const double k = drag_per_kg(sc);
  if (sc.path.accel_mps2 >= e.available_accel_mps2 - k * e.design_wind_mps)
    throw std::invalid_argument("path.accel_mps2: " + num(sc.path.accel_mps2) + " m/s^2 leaves nothing to hold against the wind: at most " +
                                num(std::max(0.0, e.available_accel_mps2 - k * e.design_wind_mps)) + " m/s^2" + air);
  if (sc.path.cruise_speed_mps > e.max_speed_mps)
    throw std::invalid_argument("path.cruise_speed_mps: " + num(sc.path.cruise_speed_mps) +
                                " m/s is more than the vehicle can hold on its slowest leg, in the wind along and across it: at most " +
                                num(e.max_speed_mps) + " m/s" + air);
  const PathParams& pp = sc.path;
  for (size_t i = 1; i + 1 < pp.waypoints_m.size(); ++i) {
    const double R = i < pp.turn_radius_m.size() && std::isfinite(pp.turn_radius_m[i]) ? pp.turn_radius_m[i]
                                                                                       : pp.default_turn_radius_m;
    if (R < e.min_turn_radius_m[i])
      throw std::invalid_argument("path.turn_radius_m: a turn of " + num(R) + " m at waypoint " + std::to_string(i) + ", at " +
                                  num(sc.path.cruise_speed_mps) + " m/s, is tighter than the vehicle can fly with its outer slot " +
                                  num(e.outer_slot_m) + " m out in the wind it meets there: at least " +
                                  num(e.min_turn_radius_m[i]) + " m" + air);
  }
  // Start positions against the first reference: the path's start for the leader, the
  // initial slot for a follower.
  const PathReference path(sc.path);
  const FormationSchedule sched = sc.schedule();
  const PathSample p0 = path.at(0.0);
  const Eigen::Vector3d L0(p0.p_W.x(), p0.p_W.y(), sc.altitude.initial_m);
  for (size_t i = 0; i < sc.vehicles.size(); ++i) {
    const VehicleSpec& v = sc.vehicles[i];
    const Eigen::Vector3d ref = v.role == Role::Leader ? L0 : formation_point(L0, p0.tangent_W, sched.offset(v.id, 0.0));
    const double d = (v.initial_position_m - ref).norm();
    if (d > kMaxStartOffsetM)
      throw std::invalid_argument("vehicles[" + std::to_string(i) + "].position_m: vehicle " + std::to_string(v.id) +
                                  " starts " + num(d) + " m from its first reference (at most " + num(kMaxStartOffsetM) +
                                  " m; it would dash there at full tilt): start it near its slot, or start the path "
                                  "where it is (docs/feasibility.md)");
  }
}

}  // namespace skein
