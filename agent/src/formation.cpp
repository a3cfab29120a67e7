#include "skein/agent/formation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "skein/plant/rotation.hpp"

namespace skein::agent {

FormationSchedule::FormationSchedule(std::vector<Pattern> patterns, const std::string& initial,
                                     std::vector<PatternChange> changes)
    : changes_(std::move(changes)) {
  auto find = [&](const std::string& name) -> const Pattern& {
    for (const Pattern& p : patterns)
      if (p.name == name) return p;
    throw std::invalid_argument("unknown formation pattern '" + name + "'");
  };
  std::vector<const Pattern*> sequence{&find(initial)};  // initial, then one per change
  double last = -1e300;
  for (const PatternChange& c : changes_) {
    if (!(c.t_s >= last)) throw std::invalid_argument("formation changes must be in time order");
    if (!(c.transition_s > 0)) throw std::invalid_argument("formation change: transition_s must be > 0");
    last = c.t_s;
    sequence.push_back(&find(c.pattern));
  }
  for (const Pattern* p : sequence)
    for (const auto& [id, o] : p->offsets_m) slots_[id];
  for (auto& [id, v] : slots_)
    for (const Pattern* p : sequence) {
      const auto it = p->offsets_m.find(id);
      v.push_back(it == p->offsets_m.end() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : it->second);
    }
}

const std::vector<Eigen::Vector3d>& FormationSchedule::slots(int id) const {
  static const std::vector<Eigen::Vector3d> none;
  const auto it = slots_.find(id);
  return it == slots_.end() ? none : it->second;
}

Eigen::Vector3d FormationSchedule::blend(const std::vector<Eigen::Vector3d>& slots, double t) const {
  if (slots.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d o = slots[0];
  for (size_t i = 0; i < changes_.size(); ++i) {
    const PatternChange& c = changes_[i];
    if (t < c.t_s) break;
    const double s = std::min(1.0, (t - c.t_s) / c.transition_s);
    o += (3 * s * s - 2 * s * s * s) * (slots[i + 1] - o);
  }
  return o;
}

Eigen::Vector3d FormationSchedule::offset(int id, double t) const { return blend(slots(id), t); }

bool FormationSchedule::fixed_over(double t0, double t1) const {
  for (const PatternChange& c : changes_)
    if (t1 >= c.t_s && t0 < c.t_s + c.transition_s) return false;
  return true;
}

bool FormationSchedule::changing(double t) const {
  for (const PatternChange& c : changes_)
    if (t >= c.t_s && t < c.t_s + c.transition_s) return true;
  return false;
}

Eigen::Vector3d formation_point(const Eigen::Vector3d& p_L, const Eigen::Vector2d& t,
                                const Eigen::Vector3d& o) {
  const Eigen::Vector2d n(-t.y(), t.x());
  const Eigen::Vector2d xy = o.x() * t + o.y() * n;
  return p_L + Eigen::Vector3d(xy.x(), xy.y(), o.z());
}

void generate_references(const LeaderTrajectory& L, const std::vector<Eigen::Vector2d>& tangents,
                         double t0, double dt, const FormationSchedule& schedule,
                         std::vector<FormationRefMsg>* refs) {
  const size_t n = static_cast<size_t>(L.samples());
  if (tangents.size() != n) throw std::invalid_argument("generate_references: one tangent per sample");
  // Heading rate of the tangential frame, by central differences of its angle.
  thread_local std::vector<double> psi_dot;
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
  thread_local std::vector<const std::vector<Eigen::Vector3d>*> slots;
  thread_local std::vector<Eigen::Vector3d> o;
  slots.resize(nf);
  o.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    FormationRefMsg& r = (*refs)[f];
    r.p_W.resize(n);
    r.v_W.resize(n);
    slots[f] = &schedule.slots(r.follower_id);
    o[f] = schedule.blend(*slots[f], t0);
  }
  for (size_t j = 0; j < n; ++j) {
    if (!fixed)
      for (size_t f = 0; f < nf; ++f) o[f] = schedule.blend(*slots[f], t0 + static_cast<double>(j) * dt);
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

void ConsensusParams::validate() const {
  if (!std::isfinite(gain) || gain < 0 || gain > 5)
    throw std::invalid_argument("controller.consensus.gain: must be in [0, 5]");
  if (!std::isfinite(max_difference_m) || max_difference_m <= 0)
    throw std::invalid_argument("controller.consensus.max_difference_m: must be positive");
}

Eigen::Vector2d consensus_correction(int self, const Eigen::Vector2d& e_self, const Inbox& inbox,
                                     const ConsensusParams& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  if (p.gain == 0.0) return c;
  const std::vector<int>* nb = nullptr;
  if (!p.all_to_all) {
    const auto it = p.neighbours.find(self);
    if (it == p.neighbours.end()) return c;
    nb = &it->second;
  }
  for (const VehicleStateMsg* s : inbox.states) {
    if (s->role != Role::Follower || s->vehicle_id == self || s->mode != Mode::Tracking) continue;
    if (nb && std::find(nb->begin(), nb->end(), s->vehicle_id) == nb->end()) continue;
    Eigen::Vector2d d = s->formation_error_m.head<2>() - e_self;
    const double n = d.norm();
    if (n > p.max_difference_m) d *= p.max_difference_m / n;
    c += d;
  }
  return p.gain * c;
}

}  // namespace skein::agent
