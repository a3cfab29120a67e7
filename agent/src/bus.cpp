#include "skein/agent/bus.hpp"

namespace skein::agent {

void InMemoryBus::commit() {
  for (auto& [id, m] : pending_states_) states_[id] = m;
  for (auto& [id, m] : pending_refs_) refs_[id] = std::move(m);
  pending_states_.clear();
  pending_refs_.clear();
}

void InMemoryBus::remove(int id) {
  states_.erase(id);
  pending_states_.erase(id);
}

Inbox InMemoryBus::inbox_for(int id) const {
  Inbox in;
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
