#include "skein/control/consensus.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace skein {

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

}  // namespace skein
