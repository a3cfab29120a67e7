#include "skein/control/leadership.hpp"

#include <algorithm>

namespace skein {

ElectionResult elect(int self, Role role, Leadership view, const std::vector<Heard>& heard, std::int64_t k,
                     std::int64_t live_steps, int voters, bool self_votes) {
  auto live = [&](const Heard& h) { return h.step >= 0 && k - h.step <= live_steps; };
  ElectionResult r;
  r.role = role;
  // 1. The strongest live leader heard, against the view (and ourselves when leading).
  if (role == Role::Leader) view = Leadership{self, view.term};
  for (const Heard& h : heard)
    if (h.id != self && h.role == Role::Leader && live(h) &&
        (h.term > view.term || (h.term == view.term && h.id < view.leader)))
      view = Leadership{h.id, h.term};
  // 2. A leader that is not the strongest steps down.
  if (role == Role::Leader && view.leader != self) {
    r.role = Role::Follower;
    r.stepped_down = true;
  }
  // 3. A follower without a live leader: the lowest live witness takes over.
  if (r.role == Role::Follower && !r.stepped_down) {
    bool leader_live = false;
    for (const Heard& h : heard)
      if (h.id == view.leader && live(h)) leader_live = true;
    r.leader_lost = !leader_live && view.leader != self;
    if (r.leader_lost && self_votes) {
      int candidate = self, live_count = 1, lost_count = 1;
      // A vehicle may be heard twice (a leader's state and its reference): counted once, by
      // its first live entry.
      std::vector<std::pair<int, size_t>> order;
      order.reserve(heard.size());
      for (size_t i = 0; i < heard.size(); ++i) order.emplace_back(heard[i].id, i);
      std::sort(order.begin(), order.end());
      int counted = -1;  // ids are >= 0
      for (const auto& [id, i] : order) {
        const Heard& h = heard[i];
        if (!live(h) || id == counted) continue;
        counted = id;
        if (!h.votes) continue;
        ++live_count;
        if (h.id != view.leader && h.role == Role::Follower && h.id < candidate) candidate = h.id;
        if (h.role == Role::Follower && h.leader_lost && h.term == view.term) ++lost_count;
      }
      if (candidate == self && 2 * live_count > voters && 2 * lost_count > voters) {
        r.role = Role::Leader;
        r.took_over = true;
        r.leader_lost = false;
        view = Leadership{self, view.term + 1};
      }
    }
  }
  r.view = view;
  return r;
}

}  // namespace skein
