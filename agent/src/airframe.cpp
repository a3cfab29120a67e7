#include "skein/agent/airframe.hpp"

namespace skein::agent {
namespace {

plant::DisturbanceParams per_vehicle(plant::DisturbanceParams d, int id) {
  d.seed = d.seed * 1000003ull + static_cast<std::uint64_t>(id);  // one stream per vehicle
  return d;
}

}  // namespace

Airframe::Airframe(const Scenario& sc, int id)
    : sc_(sc),
      id_(id),
      disturbance_(per_vehicle(sc.disturbance, id)),
      truth_(plant::QuadrotorState::hover(sc.vehicle, sc.spec(id).initial_position_m, sc.spec(id).initial_yaw_rad)) {}

void Airframe::step(std::int64_t k, const AttitudeCommand& cmd) {
  const int n = sc_.plant_substeps();
  const double h = sc_.plant_dt_s;
  const double t0 = static_cast<double>(k) * sc_.control_dt_s;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    plant::Environment env;
    env.wind_W = disturbance_.advance_wind(h);
    for (const ForceEvent& f : sc_.force_events)
      if (f.vehicle == id_ && t >= f.t_s && t < f.t_s + f.duration_s) env.force_W += f.force_W_N;
    const Eigen::Vector4d rotors = attitude_control(truth_, cmd, sc_.controller.attitude, sc_.vehicle);
    truth_ = plant::step(truth_, rotors, sc_.vehicle, env, h);
  }
}

}  // namespace skein::agent
