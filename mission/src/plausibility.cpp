#include "skein/mission/plausibility.hpp"

#include <algorithm>
#include <cmath>

#include "skein/mission/feasibility.hpp"
#include "skein/control/path.hpp"

namespace skein {

Plausibility Plausibility::of(const Scenario& sc) {
  Plausibility p;
  p.dt_s = sc.control_dt_s;
  double reach = 0.0;  // the largest slot offset
  for (const Pattern& pat : sc.patterns)
    for (const auto& [id, o] : pat.offsets_m) reach = std::max(reach, o.norm());
  double top = sc.altitude.initial_m;
  for (const AltitudeSegment& s : sc.altitude.segments)
    if (!s.hold) top = std::max(top, s.target_m);
  for (const Eigen::Vector2d& w : sc.path.waypoints_m) p.box.extend(Eigen::Vector3d(w.x(), w.y(), top));
  for (const VehicleSpec& v : sc.vehicles) {
    p.box.extend(v.initial_position_m);
    top = std::max(top, v.initial_position_m.z());
  }
  const Eigen::Vector3d grow = Eigen::Vector3d::Constant(reach + kMarginM);
  p.box = Eigen::AlignedBox3d(p.box.min() - grow, p.box.max() + grow);
  p.box.min().z() = kFloorM;
  p.box.max().z() = top + reach + kMarginM;
  const double envelope = flight_envelope(sc).max_speed_mps;
  p.max_speed_mps = std::max(20.0, 3.0 * (std::isfinite(envelope) ? envelope : sc.path.cruise_speed_mps));
  // A second of steps, plus what the network model may hold back.
  p.step_window = static_cast<std::int64_t>(std::ceil(1.0 / sc.control_dt_s)) + sc.network_retention_steps();
  return p;
}

const char* Plausibility::check(const VehicleStateMsg& m, std::int64_t now_step) const {
  if (m.step > now_step + step_window) return "step from the future";
  if (!box.contains(m.p_W) || !box.contains(m.truth_p_W)) return "position outside the mission's bounds";
  if (m.v_W.norm() > max_speed_mps || m.truth_v_W.norm() > max_speed_mps) return "speed beyond the vehicle's";
  return "";
}

const char* Plausibility::check(const FormationRefMsg& m, std::int64_t now_step) const {
  if (m.issue_step > now_step + step_window) return "step from the future";
  if (m.p_W.size() != m.v_W.size()) return "horizon inconsistent with its velocities";
  for (std::size_t j = 0; j < m.p_W.size(); ++j) {
    if (!box.contains(m.p_W[j])) return "position outside the mission's bounds";
    if (m.v_W[j].norm() > max_speed_mps) return "speed beyond the vehicle's";
    if (j > 0 && (m.p_W[j] - m.p_W[j - 1] - 0.5 * (m.v_W[j] + m.v_W[j - 1]) * m.dt_s).norm() > max_speed_mps * m.dt_s)
      return "horizon inconsistent with its velocities";
  }
  return "";
}

}  // namespace skein
