#include "skein/agent/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <limits>
#include "skein/agent/formation.hpp"
#include "skein/agent/path.hpp"

namespace skein::agent {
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

/// The acceleration needed in a turn of radius R at speed v for the slot c outside it.
double turn_accel(const Scenario& sc, const FlightEnvelope& e, double v, double R) {
  const double c = e.outer_slot_m, vo = v * (R + c) / R;
  return drag_per_kg(sc) * (vo + e.design_wind_mps) + vo * vo / (R + c);
}

std::vector<double> turn_radii(const Scenario& sc) {
  std::vector<double> out;
  const PathParams& p = sc.path;
  for (size_t i = 1; i + 1 < p.waypoints_m.size(); ++i)
    out.push_back(i < p.turn_radius_m.size() && std::isfinite(p.turn_radius_m[i]) ? p.turn_radius_m[i]
                                                                                   : p.default_turn_radius_m);
  return out;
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
  double w = 0.0;
  for (double h : {sc.altitude.initial_m, top}) w = std::max(w, sc.atmosphere.mean_wind_W(h).head<2>().norm());
  double sigma = sc.atmosphere.gusts.sigma_mps;
  if (sc.atmosphere.turbulence.enabled) {
    const double su = plant::dryden_low_altitude(sc.atmosphere.turbulence.height_m, sc.atmosphere.turbulence.w20_mps).sigma_mps(0);
    sigma = std::hypot(sigma, su);
  }
  e.design_wind_mps = w + 2.0 * sigma;
  for (const Pattern& p : sc.patterns)
    for (const auto& [id, o] : p.offsets_m) e.outer_slot_m = std::max(e.outer_slot_m, o.head<2>().norm());
  e.max_speed_mps = std::max(0.0, (a - sc.path.accel_mps2) / drag_per_kg(sc) - e.design_wind_mps);
  // The tightest radius at cruise: turn_accel falls with R; bisect on [c + 0.01, 1e5].
  const double v = sc.path.cruise_speed_mps;
  double lo = 0.01, hi = 1e5;
  if (turn_accel(sc, e, v, hi) > a) {
    e.min_turn_radius_m = std::numeric_limits<double>::infinity();
  } else {
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (turn_accel(sc, e, v, mid) > a ? lo : hi) = mid;
    }
    e.min_turn_radius_m = hi;
  }
  return e;
}

void check_feasible(const Scenario& sc) {
  const FlightEnvelope e = flight_envelope(sc);
  const std::string air = " in " + num(e.design_wind_mps) + " m/s of design wind (mean + 2 sigma), tilt limit " +
                          num(sc.controller.attitude.tilt_limit_rad * 180.0 / M_PI) +
                          " deg (docs/feasibility.md)";
  const double k = drag_per_kg(sc);
  if (sc.path.accel_mps2 >= e.available_accel_mps2 - k * e.design_wind_mps)
    throw std::invalid_argument("path.accel_mps2: " + num(sc.path.accel_mps2) + " m/s^2 leaves nothing to hold against the wind: at most " +
                                num(std::max(0.0, e.available_accel_mps2 - k * e.design_wind_mps)) + " m/s^2" + air);
  if (sc.path.cruise_speed_mps > e.max_speed_mps)
    throw std::invalid_argument("path.cruise_speed_mps: " + num(sc.path.cruise_speed_mps) +
                                " m/s is more than the vehicle can hold: at most " + num(e.max_speed_mps) + " m/s" + air);
  for (double R : turn_radii(sc))
    if (R < e.min_turn_radius_m)
      throw std::invalid_argument("path.turn_radius_m: a turn of " + num(R) + " m at " + num(sc.path.cruise_speed_mps) +
                                  " m/s is tighter than the vehicle can fly with its outer slot " + num(e.outer_slot_m) +
                                  " m out: at least " + num(e.min_turn_radius_m) + " m" + air);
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

}  // namespace skein::agent
