// The airframe: one vehicle's "real world" and the inner loop of its flight controller.
// It owns the true 6-DOF state (plant/quadrotor.hpp), the air it flies in
// (plant/atmosphere.hpp: mean wind, the flight's shared turbulence field, its own gusts),
// its sensors (plant/sensors.hpp), the scenario's force events on this vehicle, and the
// attitude loop with its rotor allocation (attitude.hpp), which runs at the plant rate.
//
// One control period [t_k, t_k+1], t_k = k dt_control, with n = dt_control / dt_plant:
//   for i = 0..n-1, t = t_k + i dt_plant:
//     wind_W   = atmosphere.wind(t, p, dt_plant)
//     force_W  = sum of the force events on this vehicle active at t
//     rotors   = attitude_control(truth, command)          (inner loop, held command)
//     truth    = RK4 step of the plant over dt_plant
// measure(k) is the sensor reading at t_k, from its own seeded stream.
//
// Nothing here knows of formations, other vehicles or messages.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "skein/control/attitude.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/plant/atmosphere.hpp"
#include "skein/plant/quadrotor.hpp"
#include "skein/plant/sensors.hpp"

namespace skein {

/// The scenario's turbulence field (null when turbulence is off), shared by every vehicle.
std::shared_ptr<const plant::TurbulenceField> turbulence_field(const Scenario& sc);

class Airframe {
 public:
  /// At rest in hover at the vehicle's initial position and yaw. `field` is the flight's
  /// turbulence (built from the scenario when not given).
  Airframe(const Scenario& sc, int id, std::shared_ptr<const plant::TurbulenceField> field = nullptr,
           const Eigen::Vector3d* start_W = nullptr);  // start: in hover there (default: the scenario's)

  int id() const { return id_; }
  const plant::QuadrotorState& truth() const { return truth_; }
  /// What the sensors report at step k (only with the scenario's sensors on).
  plant::Measurement measure(std::int64_t k) { return sensors_->measure(k, truth_); }
  bool has_sensors() const { return sensors_.has_value(); }
  /// Flies the control period [t_k, t_k+1] holding cmd (the inner loop at the plant rate).
  void step(std::int64_t k, const AttitudeCommand& cmd);

 private:
  // What it takes from the scenario, by value.
  int id_;
  int substeps_;
  double plant_dt_s_, control_dt_s_;
  std::vector<ForceEvent> forces_;  // this vehicle's, in the scenario's order
  AttitudeParams attitude_;
  plant::QuadrotorParams vehicle_;
  plant::Atmosphere atmosphere_;
  std::optional<plant::Sensors> sensors_;
  plant::QuadrotorState truth_;
};

}  // namespace skein
