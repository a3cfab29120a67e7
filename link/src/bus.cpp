#include "skein/link/bus.hpp"

#include <algorithm>

namespace skein {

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
    for (const auto& [key, m] : pending_refs_) {
      auto& h = ref_history_[key];
      h[m.issue_step] = m;
      while (static_cast<std::int64_t>(h.size()) > keep_) h.erase(h.begin());
    }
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

Inbox InMemoryBus::inbox_for(int id, int leader) const {
  Inbox in;
  if (impaired()) {
    const std::int64_t k = next_step_;
    for (const auto& [other, h] : state_history_) {
      if (other == id || h.empty()) continue;
      const std::int64_t s = net_->newest_visible(other, id, TopicClass::States, k);
      if (s >= h.front().step && s <= h.back().step) in.states.push_back(&h[static_cast<size_t>(s - h.front().step)]);
    }
    const int author = author_for(id, leader);
    const auto r = ref_history_.find({id, author});
    if (r != ref_history_.end()) {
      const auto at = r->second.find(net_->newest_visible(author, id, TopicClass::References, k));
      if (at != r->second.end()) in.reference = &at->second;
    }
    return in;
  }
  const auto it = refs_.find({id, author_for(id, leader)});
  if (it != refs_.end()) in.reference = &it->second;
  for (const auto& [other, m] : states_)
    if (other != id) in.states.push_back(&m);
  return in;
}

int InMemoryBus::author_for(int id, int leader) const {
  if (leader >= 0) return leader;
  int author = -1;
  std::int64_t newest = -1;
  for (const auto& [key, m] : refs_)
    if (key.first == id && m.issue_step > newest) {
      newest = m.issue_step;
      author = key.second;
    }
  return author;
}

std::vector<VehicleStateMsg> InMemoryBus::states() const {
  std::vector<VehicleStateMsg> out;
  for (const auto& [id, m] : states_) out.push_back(m);
  return out;
}

}  // namespace skein
