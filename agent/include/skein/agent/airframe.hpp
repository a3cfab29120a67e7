// The airframe: one vehicle's "real world" and the inner loop of its flight controller.
// It owns the true 6-DOF state (plant/quadrotor.hpp), the wind and sensor disturbances
// (plant/disturbance.hpp), the scenario's force events on this vehicle, and the attitude
// loop with its rotor allocation (attitude.hpp), which runs at the plant rate.
//
// One control period [t_k, t_k+1], t_k = k dt_control, with n = dt_control / dt_plant:
//   for i = 0..n-1, t = t_k + i dt_plant:
//     wind_W   = disturbance.advance_wind(dt_plant)
//     force_W  = sum of the force events on this vehicle active at t
//     rotors   = attitude_control(truth, command)          (inner loop, held command)
//     truth    = RK4 step of the plant over dt_plant
// measure() is the sensor: the true state plus the scenario's noise, drawn from the same
// seeded stream as the wind (one stream per vehicle), so the order of calls is part of
// the flight: measure at t_k, then step.
//
// Nothing here knows of formations, other vehicles or messages.
#pragma once

#include <cstdint>

#include "skein/agent/attitude.hpp"
#include "skein/agent/scenario.hpp"
#include "skein/plant/disturbance.hpp"
#include "skein/plant/quadrotor.hpp"

namespace skein::agent {

class Airframe {
 public:
  /// At rest in hover at the vehicle's initial position and yaw.
  Airframe(const Scenario& sc, int id);

  int id() const { return id_; }
  const plant::QuadrotorState& truth() const { return truth_; }
  /// What the sensors report of the true state now.
  plant::QuadrotorState measure() { return disturbance_.measure(truth_); }
  /// Flies the control period [t_k, t_k+1] holding cmd (the inner loop at the plant rate).
  void step(std::int64_t k, const AttitudeCommand& cmd);

 private:
  const Scenario& sc_;
  int id_;
  plant::Disturbance disturbance_;
  plant::QuadrotorState truth_;
};

}  // namespace skein::agent
