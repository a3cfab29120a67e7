#include "skein/agent/bus.hpp"

#include <algorithm>

namespace skein::agent {

namespace {
template <class Msg>
void retain(std::deque<Msg>* h, const Msg& m, std::int64_t keep) {
  h->push_back(m);
  while (static_cast<std::int64_t>(h->size()) > keep) h->pop_front();
}
}  // namespace

void InMemoryBus::commit() {
  if (impaired()) {
    for (const auto& [id, m] : pending_states_) {
      retain(&state_history_[id], m, keep_);
      next_step_ = std::max(next_step_, m.step + 1);
    }
    for (const auto& [id, m] : pending_refs_) retain(&ref_history_[id], m, keep_);
  }
  for (auto& [id, m] : pending_states_) states_[id] = m;
  for (auto& [id, m] : pending_refs_) refs_[id] = std::move(m);
  pending_states_.clear();
  pending_refs_.clear();
}

void InMemoryBus::remove(int id) {
  states_.erase(id);
  pending_states_.erase(id);
  state_history_.erase(id);
}

Inbox InMemoryBus::inbox_for(int id) const {
  Inbox in;
  if (impaired()) {
    const std::int64_t k = next_step_;
    for (const auto& [other, h] : state_history_) {
      if (other == id || h.empty()) continue;
      const std::int64_t s = net_->newest_visible(other, id, TopicClass::States, k);
      if (s >= h.front().step && s <= h.back().step) in.states.push_back(&h[static_cast<size_t>(s - h.front().step)]);
    }
    const auto r = ref_history_.find(id);
    if (r != ref_history_.end() && !r->second.empty()) {
      const auto& h = r->second;
      const std::int64_t s = net_->newest_visible(h.back().leader_id, id, TopicClass::References, k);
      if (s >= h.front().issue_step && s <= h.back().issue_step) in.reference = &h[static_cast<size_t>(s - h.front().issue_step)];
    }
    return in;
  }
  const auto it = refs_.find(id);
  if (it != refs_.end()) in.reference = &it->second;
  for (const auto& [other, m] : states_)
    if (other != id) in.states.push_back(&m);
  return in;
}

std::vector<VehicleStateMsg> InMemoryBus::states() const {
  std::vector<VehicleStateMsg> out;
  for (const auto& [id, m] : states_) out.push_back(m);
  return out;
}

}  // namespace skein::agent
