#include "skein/mission/completion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "skein/control/formation.hpp"
#include "skein/control/path.hpp"
#include "skein/mission/feasibility.hpp"

namespace skein {

void complete(Scenario* sc) {
  const auto written = [&](size_t i) { return i >= sc->authored.position.size() || sc->authored.position[i]; };
  int leader_index = -1;
  for (size_t i = 0; i < sc->vehicles.size(); ++i)
    if (sc->vehicles[i].role == Role::Leader) leader_index = static_cast<int>(i);
  if (leader_index < 0) throw std::invalid_argument("vehicles: the swarm has no leader");
  const VehicleSpec& L = sc->vehicles[leader_index];
  if (!sc->authored.altitude_initial) sc->altitude.initial_m = L.initial_position_m.z();
  if (!sc->authored.turbulence_height) sc->atmosphere.turbulence.height_m = std::max(sc->altitude.initial_m, 1.0);
  sc->path.initial_heading_rad = L.initial_yaw_rad;
  if (!sc->authored.turn_radius) {
    if (!sc->authored.turn_radius_m.empty()) sc->path.turn_radius_m = sc->authored.turn_radius_m;
    // The derived radius, and each turn widened to what the vehicle can fly there in the
    // wind it meets (a turn whose radius is written keeps it).
    sc->path.default_turn_radius_m = sc->derived_turn_radius_m();
    const std::vector<double> flyable = flight_envelope(*sc).min_turn_radius_m;
    double widest = 0.0;
    for (size_t i = 0; i < flyable.size() && i < sc->path.turn_radius_m.size(); ++i)
      if (!std::isfinite(sc->path.turn_radius_m[i]) && std::isfinite(flyable[i]) && flyable[i] > sc->path.default_turn_radius_m) {
        sc->path.turn_radius_m[i] = std::ceil(flyable[i]);
        widest = std::max(widest, sc->path.turn_radius_m[i]);
      }
    try {
      (void)PathReference(sc->path);
    } catch (const std::invalid_argument&) {
      if (widest > 0)
        throw std::invalid_argument("path.waypoints_m: in this air the vehicle needs turns of up to " +
                                    std::to_string(static_cast<int>(widest)) +
                                    " m (docs/feasibility.md), which these waypoints leave no room for: "
                                    "lengthen the legs, fly slower or raise controller.tilt_limit_deg");
      throw;
    }
  }
  // Followers without a position start on their slot of the initial pattern.
  sc->validate();
  const PathReference path(sc->path);
  const FormationSchedule sched = sc->schedule();
  for (size_t i = 0; i < sc->vehicles.size(); ++i)
    if (!written(i))
      sc->vehicles[i].initial_position_m = formation_point(
          L.initial_position_m, path.at(0.0).tangent_W, sched.offset(sc->vehicles[i].id, 0.0));
  auto g = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return std::string(b);
  };
  for (size_t i = 0; i < sc->vehicles.size(); ++i)
    if (sc->vehicles[i].initial_position_m.z() < 0)
      throw std::invalid_argument("vehicles[" + std::to_string(i) + "]" + (written(i) ? ".position_m" : "") +
                                  ": vehicle " + std::to_string(sc->vehicles[i].id) + " starts below the ground (z = " +
                                  g(sc->vehicles[i].initial_position_m.z()) + " m)");
  if (sc->criteria.min_separation_m && sc->vehicles.size() > 1) {
    double closest = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < sc->vehicles.size(); ++i)
      for (size_t j = i + 1; j < sc->vehicles.size(); ++j)
        closest = std::min(closest, (sc->vehicles[i].initial_position_m - sc->vehicles[j].initial_position_m).norm());
    if (*sc->criteria.min_separation_m > closest)
      throw std::invalid_argument("criteria.min_separation_m: " + g(*sc->criteria.min_separation_m) +
                                  " m can never pass: two vehicles start " + g(closest) + " m apart");
  }
  check_feasible(*sc);
}

}  // namespace skein
