#include "skein/agent/formation_reference.hpp"

#include <stdexcept>

#include "skein/plant/rotation.hpp"

namespace skein::agent {

void generate_references(const LeaderTrajectory& L, const std::vector<Eigen::Vector2d>& tangents,
                         double t0, double dt, const FormationSchedule& schedule,
                         std::vector<FormationRefMsg>* refs, ReferenceWorkspace* ws, int rebase_slot) {
  const size_t n = static_cast<size_t>(L.samples());
  if (tangents.size() != n) throw std::invalid_argument("generate_references: one tangent per sample");
  // Heading rate of the tangential frame, by central differences of its angle.
  std::vector<double>& psi_dot = ws->psi_dot;
  psi_dot.resize(n);
  // The angle between neighbouring unit tangents, atan2(t_a x t_b, t_a . t_b): no wrap needed.
  const double per_step[3] = {0.0, 1.0 / dt, 0.5 / dt};  // 1 / ((b - a) dt), no division per sample
  for (size_t j = 0; j < n; ++j) {
    const size_t a = j == 0 ? 0 : j - 1, b = j + 1 < n ? j + 1 : j;
    const Eigen::Vector2d &ta = tangents[a], &tb = tangents[b];
    const double c = ta.x() * tb.y() - ta.y() * tb.x(), d = ta.dot(tb);
    psi_dot[j] = plant::atan2_small(c, d) * per_step[b - a];
  }
  // Sample by sample, every follower: each leader sample and its rotation are read once.
  const bool fixed = schedule.fixed_over(t0, t0 + static_cast<double>(n) * dt);
  const size_t nf = refs->size();
  std::vector<const std::vector<Eigen::Vector3d>*>& slots = ws->slots;
  std::vector<Eigen::Vector3d>& o = ws->offsets;
  slots.resize(nf);
  o.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    FormationRefMsg& r = (*refs)[f];
    r.p_W.resize(n);
    r.v_W.resize(n);
    slots[f] = &schedule.slots(r.slot_id >= 0 ? r.slot_id : r.follower_id);
    o[f] = schedule.blend(*slots[f], t0);
  }
  const std::vector<Eigen::Vector3d>& base = schedule.slots(rebase_slot);  // empty: no rebase
  if (!base.empty())
    for (size_t f = 0; f < nf; ++f) o[f] -= schedule.blend(base, t0);
  for (size_t j = 0; j < n; ++j) {
    if (!fixed)
      for (size_t f = 0; f < nf; ++f) {
        const double tj = t0 + static_cast<double>(j) * dt;
        o[f] = schedule.blend(*slots[f], tj);
        if (!base.empty()) o[f] -= schedule.blend(base, tj);
      }
    const Eigen::Index i = static_cast<Eigen::Index>(j);
    const double tx = tangents[j].x(), ty = tangents[j].y(), w = psi_dot[j];
    const double px = L.x(0, i), vx = L.x(1, i), py = L.y(0, i), vy = L.y(1, i), pz = L.z(0, i), vz = L.z(1, i);
    for (size_t f = 0; f < nf; ++f) {
      // (1)-(2) written out: rel = a t + c n, n = (-t_y, t_x).
      const double rx = o[f].x() * tx - o[f].y() * ty, ry = o[f].x() * ty + o[f].y() * tx;
      FormationRefMsg& r = (*refs)[f];
      r.p_W[j] = Eigen::Vector3d(px + rx, py + ry, pz + o[f].z());
      r.v_W[j] = Eigen::Vector3d(vx - w * ry, vy + w * rx, vz);
    }
  }
}

}  // namespace skein::agent
