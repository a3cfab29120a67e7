#include "skein/control/formation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>


namespace skein {

FormationSchedule::FormationSchedule(std::vector<Pattern> patterns, const std::string& initial,
                                     std::vector<PatternChange> changes)
    : changes_(std::move(changes)) {
  auto find = [&](const std::string& name) -> const Pattern& {
    for (const Pattern& p : patterns)
      if (p.name == name) return p;
    throw std::invalid_argument("unknown formation pattern '" + name + "'");
  };
  // No pattern at all (a swarm of one leader): every offset is zero.
  if (patterns.empty() && initial.empty() && changes_.empty()) return;
  std::vector<const Pattern*> sequence{&find(initial)};  // initial, then one per change
  double last = -1e300;
  for (const PatternChange& c : changes_) {
    if (!(c.t_s >= last)) throw std::invalid_argument("formation changes must be in time order");
    if (!(c.transition_s > 0)) throw std::invalid_argument("formation change: transition_s must be > 0");
    last = c.t_s;
    sequence.push_back(&find(c.pattern));
  }
  for (const Pattern* p : sequence)
    for (const auto& [id, o] : p->offsets_m) {
      if (id < 0) throw std::invalid_argument("formation pattern '" + p->name + "': negative vehicle id");
      if (static_cast<size_t>(id) >= slots_.size()) slots_.resize(static_cast<size_t>(id) + 1);
      slots_[static_cast<size_t>(id)].resize(1);  // marked: filled below
    }
  for (size_t id = 0; id < slots_.size(); ++id) {
    std::vector<Eigen::Vector3d>& v = slots_[id];
    if (v.empty()) continue;
    v.clear();
    for (const Pattern* p : sequence) {
      const auto it = p->offsets_m.find(static_cast<int>(id));
      v.push_back(it == p->offsets_m.end() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : it->second);
    }
  }
}

const std::vector<Eigen::Vector3d>& FormationSchedule::slots(int id) const {
  static const std::vector<Eigen::Vector3d> none;
  return id >= 0 && static_cast<size_t>(id) < slots_.size() ? slots_[static_cast<size_t>(id)] : none;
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

}  // namespace skein
