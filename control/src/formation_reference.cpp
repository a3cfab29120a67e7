#include "skein/control/formation_reference.hpp"

#include <algorithm>
#include <stdexcept>

#include "skein/plant/rotation.hpp"

namespace skein {

namespace {

/// generate_references on refs[0..nf): each reference is computed on its own, so one made
/// alone has exactly the values it has among all.
void generate(const LeaderTrajectory& L, const std::vector<Eigen::Vector2d>& tangents, double t0, double dt,
              const FormationSchedule& schedule, FormationRefMsg* refs, size_t nf, ReferenceWorkspace* ws,
              int rebase_slot) {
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
  std::vector<const std::vector<Eigen::Vector3d>*>& slots = ws->slots;
  std::vector<Eigen::Vector3d>& o = ws->offsets;
  slots.resize(nf);
  o.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    FormationRefMsg& r = refs[f];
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
      FormationRefMsg& r = refs[f];
      r.p_W[j] = Eigen::Vector3d(px + rx, py + ry, pz + o[f].z());
      r.v_W[j] = Eigen::Vector3d(vx - w * ry, vy + w * rx, vz);
    }
  }
}

}  // namespace

void generate_references(const LeaderTrajectory& L, const std::vector<Eigen::Vector2d>& tangents,
                         double t0, double dt, const FormationSchedule& schedule,
                         std::vector<FormationRefMsg>* refs, ReferenceWorkspace* ws, int rebase_slot) {
  generate(L, tangents, t0, dt, schedule, refs->data(), refs->size(), ws, rebase_slot);
}



bool reference_from(const LeaderTrajectoryMsg& m, int follower, const FormationSchedule& schedule,
                    FormationRefMsg* out, ReferenceWorkspace* ws, LeaderTrajectory* L) {
  int slot = follower;
  if (m.slots.empty()) {
    if (follower == m.leader_id) return false;
  } else {
    const auto it = std::find_if(m.slots.begin(), m.slots.end(), [&](const auto& s) { return s.first == follower; });
    if (it == m.slots.end()) return false;
    slot = it->second;
  }
  const Eigen::Index n = static_cast<Eigen::Index>(m.p_W.size());
  L->resize(n);
  for (Eigen::Index j = 0; j < n; ++j) L->set(j, m.p_W[static_cast<size_t>(j)], m.v_W[static_cast<size_t>(j)]);
  out->follower_id = follower;
  out->leader_id = m.leader_id;
  out->slot_id = slot;
  out->dt_s = m.dt_s;
  out->term = m.term;
  out->issue_step = m.issue_step;
  out->issue_t_s = m.issue_t_s;
  out->sequence = m.sequence;
  generate(*L, m.tangent_W, m.issue_t_s, m.dt_s, schedule, out, 1, ws, m.rebase_slot);
  return true;
}

}  // namespace skein
