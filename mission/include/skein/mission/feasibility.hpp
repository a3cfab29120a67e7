// What the vehicle can fly in the scenario's air: the steady-state force balance of a
// quadrotor at its tilt limit (docs/feasibility.md).
//
// Horizontal: a tilted thrust T holds m g vertically and gives m g tan(theta) sideways, so
//   a_avail = eta g tan(theta_max)   (eta = 0.8 keeps a fifth of the tilt for control),
// against the drag of the airspeed, in the wind each leg and turn actually meets, and the
// path's own acceleration (k = D / m, w the mean wind at the highest flight altitude, G =
// 2 sigma of the Dryden sigma_u and the gusts, in any direction):
//   a leg of heading t:   k (|v t - w| + G) + a_ramp                      (path.accel_mps2)
//   a turn of radius R:   max over its headings t of |a_c n + k (v_o t - w)| + k G,
//                         v_o = v (R + c) / R and a_c = v_o^2 / (R + c) for the outer
//                         slot (c the largest slot offset), n toward the turn's centre;
// and the thrust: m sqrt(g^2 + a_req^2) <= 0.95 T_max.
// Cruise speed, acceleration and turn radius beyond these are refused, naming the limit.
// A vehicle that starts more than kMaxStartOffset from its first reference is refused too:
// it would dash there at full tilt (give it a position near its slot, or start the path
// where it is).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "skein/mission/scenario.hpp"

namespace skein {

struct FlightEnvelope {
  double available_accel_mps2 = 0.0;  // eta g tan(theta_max), capped by the thrust
  double design_wind_mps = 0.0;       // |w| + G, the worst the air can be from any side
  Eigen::Vector2d mean_wind_W = Eigen::Vector2d::Zero();  // w
  double gust_mps = 0.0;              // G
  double max_speed_mps = 0.0;         // the slowest leg's highest speed at the path's acceleration
  std::vector<double> min_turn_radius_m;  // per waypoint: the tightest turn flyable there at the
                                          // cruise speed (0 at the ends; infinite: none is)
  double outer_slot_m = 0.0;          // c
};

constexpr double kTiltReserve = 0.8;       // eta
constexpr double kMaxStartOffsetM = 5.0;

FlightEnvelope flight_envelope(const Scenario& sc);

/// Throws std::invalid_argument naming the key, the value and the limit.
void check_feasible(const Scenario& sc);

}  // namespace skein
