#include "skein/control/consensus.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace skein {

void ConsensusParams::validate() const {
  if (!std::isfinite(gain) || gain < 0 || gain > 5)
    throw std::invalid_argument("controller.consensus.gain: must be in [0, 5]");
  if (!std::isfinite(max_difference_m) || max_difference_m <= 0)
    throw std::invalid_argument("controller.consensus.max_difference_m: must be positive");
  if (nearest < 0 || nearest > kMaxNearest)
    throw std::invalid_argument("controller.consensus.nearest: must be in [0, 32]");
}

Eigen::Vector2d consensus_correction(int self, const Eigen::Vector2d& e_self, const Eigen::Vector3d& p_self,
                                     const Inbox& inbox, const ConsensusParams& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  if (p.gain == 0.0) return c;
  const std::vector<int>* nb = nullptr;
  if (!p.all_to_all) {
    const auto it = p.neighbours.find(self);
    if (it == p.neighbours.end()) return c;
    nb = &it->second;
  }
  auto counts = [&](const VehicleStateMsg* s) {
    if (s->role != Role::Follower || s->vehicle_id == self || s->mode != Mode::Tracking) return false;
    if (!nb && p.radius_m < std::numeric_limits<double>::infinity() &&
        (s->p_W - p_self).head<2>().squaredNorm() > p.radius_m * p.radius_m)
      return false;
    return !nb || std::find(nb->begin(), nb->end(), s->vehicle_id) != nb->end();
  };
  auto add = [&](const VehicleStateMsg* s) {
    Eigen::Vector2d d = s->formation_error_m.head<2>() - e_self;
    const double n = d.norm();
    if (n > p.max_difference_m) d *= p.max_difference_m / n;
    c += d;
  };
  if (p.nearest <= 0) {
    for (const VehicleStateMsg* s : inbox.states)
      if (counts(s)) add(s);
    return p.gain * c;
  }
  // The k closest, kept in ascending (distance, id) in a fixed buffer; then summed by id
  // (the inbox's order), so that the sum does not depend on the distances' ranking.
  struct Near {
    double d2;
    int id;
    const VehicleStateMsg* s;
  };
  std::array<Near, ConsensusParams::kMaxNearest> near;
  const int k = std::min(p.nearest, ConsensusParams::kMaxNearest);
  int m = 0;
  for (const VehicleStateMsg* s : inbox.states) {
    if (!counts(s)) continue;
    const Near x{(s->p_W - p_self).head<2>().squaredNorm(), s->vehicle_id, s};
    auto before = [](const Near& a, const Near& b) { return a.d2 != b.d2 ? a.d2 < b.d2 : a.id < b.id; };
    if (m == k && !before(x, near[static_cast<size_t>(m - 1)])) continue;
    int at = m < k ? m++ : m - 1;
    while (at > 0 && before(x, near[static_cast<size_t>(at - 1)])) {
      near[static_cast<size_t>(at)] = near[static_cast<size_t>(at - 1)];
      --at;
    }
    near[static_cast<size_t>(at)] = x;
  }
  std::sort(near.begin(), near.begin() + m, [](const Near& a, const Near& b) { return a.id < b.id; });
  for (int i = 0; i < m; ++i) add(near[static_cast<size_t>(i)].s);
  return p.gain * c;
}

}  // namespace skein
