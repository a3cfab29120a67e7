#include "skein/vehicle/airframe.hpp"

#include <algorithm>

namespace skein {

std::shared_ptr<const plant::TurbulenceField> turbulence_field(const Scenario& sc) {
  if (!sc.atmosphere.turbulence.enabled) return nullptr;
  // Every place a vehicle can be: the path's waypoints and the start positions, widened by
  // the largest formation offset and a margin.
  double extent = 0.0, offset = 0.0;
  for (const Eigen::Vector2d& w : sc.path.waypoints_m) extent = std::max(extent, w.norm());
  for (const VehicleSpec& v : sc.vehicles) extent = std::max(extent, v.initial_position_m.head<2>().norm());
  for (const Pattern& p : sc.patterns)
    for (const auto& [id, o] : p.offsets_m) offset = std::max(offset, o.norm());
  return std::make_shared<const plant::TurbulenceField>(sc.atmosphere, sc.duration_s, extent + offset + 50.0,
                                                        std::min(0.05, sc.control_dt_s * 5));
}

Airframe::Airframe(const Scenario& sc, int id, std::shared_ptr<const plant::TurbulenceField> field,
                   const Eigen::Vector3d* start_W)
    : id_(id),
      substeps_(sc.plant_substeps()),
      plant_dt_s_(sc.plant_dt_s),
      control_dt_s_(sc.control_dt_s),
      attitude_(sc.controller.attitude),
      vehicle_(sc.vehicle),
      atmosphere_(sc.atmosphere, id, field ? std::move(field) : turbulence_field(sc)),
      truth_(plant::QuadrotorState::hover(sc.vehicle, start_W ? *start_W : sc.spec(id).initial_position_m,
                                          sc.spec(id).initial_yaw_rad)) {
  for (const ForceEvent& f : sc.force_events)
    if (f.vehicle == id) forces_.push_back(f);
  if (sc.sensors.enabled) sensors_.emplace(sc.sensors, sc.control_dt_s, plant::stream_seed(sc.atmosphere.seed, id, 1));
}

void Airframe::step(std::int64_t k, const AttitudeCommand& cmd) {
  const int n = substeps_;
  const double h = plant_dt_s_;
  const double t0 = static_cast<double>(k) * control_dt_s_;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    plant::Environment env;
    env.wind_W = atmosphere_.wind(t, truth_.p_W, h);
    for (const ForceEvent& f : forces_)
      if (t >= f.t_s && t < f.t_s + f.duration_s) env.force_W += f.force_W_N;
    const Eigen::Vector4d rotors = attitude_control(truth_, cmd, attitude_, vehicle_);
    truth_ = plant::step(truth_, rotors, vehicle_, env, h);
  }
}

}  // namespace skein
