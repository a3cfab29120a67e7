// What the vehicle can fly in the scenario's air: the steady-state force balance of a
// quadrotor at its tilt limit (docs/feasibility.md).
//
// Horizontal: a tilted thrust T holds m g vertically and gives m g tan(theta) sideways, so
//   a_avail = eta g tan(theta_max)   (eta = 0.8 keeps a fifth of the tilt for control),
// against the drag of the airspeed and the path's own acceleration:
//   a_req = (D / m) (v + W) + a_path,   W = |mean wind| at the highest flight altitude
//                                          + 2 sigma (Dryden sigma_u and gust sigma),
//   a_path = a_ramp on the straight (path.accel_mps2),
//          = v_o^2 / (R + c) with v_o = v (R + c) / R for the outer slot (c the largest
//            slot offset) in a turn of radius R (the flight's tightest);
// and the thrust: m sqrt(g^2 + a_req^2) <= 0.95 T_max.
// Cruise speed, acceleration and turn radius beyond these are refused, naming the limit.
// A vehicle that starts more than kMaxStartOffset from its first reference is refused too:
// it would dash there at full tilt (give it a position near its slot, or start the path
// where it is).
#pragma once

#include "skein/agent/scenario.hpp"

namespace skein::agent {

struct FlightEnvelope {
  double available_accel_mps2 = 0.0;  // eta g tan(theta_max), capped by the thrust
  double design_wind_mps = 0.0;       // W above
  double max_speed_mps = 0.0;         // on a straight at the path's acceleration
  double min_turn_radius_m = 0.0;     // at the cruise speed, for the outer slot
  double outer_slot_m = 0.0;          // c
};

constexpr double kTiltReserve = 0.8;       // eta
constexpr double kMaxStartOffsetM = 5.0;

FlightEnvelope flight_envelope(const Scenario& sc);

/// Throws std::invalid_argument naming the key, the value and the limit.
void check_feasible(const Scenario& sc);

}  // namespace skein::agent
