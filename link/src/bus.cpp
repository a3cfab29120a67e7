#include "skein/link/bus.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace skein {

namespace {
template <class Msg>
void retain(std::deque<Msg>* h, const Msg& m, std::int64_t keep) {
  h->push_back(m);
  while (static_cast<std::int64_t>(h->size()) > keep) h->pop_front();
}
}  // namespace

InMemoryBus::InMemoryBus(Network* network, std::int64_t keep_steps, double listen_radius_m)
    : net_(network),
      keep_(keep_steps),
      grid_(std::isfinite(listen_radius_m) ? std::max(listen_radius_m, 1.0) : 1.0),
      listening_(std::isfinite(listen_radius_m)) {}

void InMemoryBus::publish(const VehicleStateMsg& msg) {
  pending_states_[msg.vehicle_id] = msg;
  pending_state_ids_.push_back(msg.vehicle_id);
}

void InMemoryBus::publish(const FormationRefMsg& msg) {
  const RefKey key{msg.follower_id, msg.leader_id};
  pending_refs_[key] = msg;
  pending_ref_keys_.push_back(key);
}

void InMemoryBus::commit() {
  std::sort(pending_state_ids_.begin(), pending_state_ids_.end());
  pending_state_ids_.erase(std::unique(pending_state_ids_.begin(), pending_state_ids_.end()), pending_state_ids_.end());
  std::sort(pending_ref_keys_.begin(), pending_ref_keys_.end());
  pending_ref_keys_.erase(std::unique(pending_ref_keys_.begin(), pending_ref_keys_.end()), pending_ref_keys_.end());
  for (const int id : pending_state_ids_) {
    const VehicleStateMsg& m = pending_states_.at(id);
    if (impaired()) {
      retain(&state_history_[id], m, keep_);
      next_step_ = std::max(next_step_, m.step + 1);
    }
    states_[id] = m;
  }
  for (const RefKey& key : pending_ref_keys_) {
    FormationRefMsg& m = pending_refs_.at(key);
    if (impaired()) {
      auto& h = ref_history_[key];
      h[m.issue_step] = m;
      while (static_cast<std::int64_t>(h.size()) > keep_) h.erase(h.begin());
    }
    std::swap(refs_[key], m);  // the old one's storage is the next step's
  }
  pending_state_ids_.clear();
  pending_ref_keys_.clear();
  index();
}

void InMemoryBus::index() {
  by_id_.clear();
  grid_ids_.clear();
  std::vector<Eigen::Vector3d> points;
  for (const auto& [id, m] : states_) {
    if (static_cast<size_t>(id) >= by_id_.size()) by_id_.resize(static_cast<size_t>(id) + 1, nullptr);
    by_id_[static_cast<size_t>(id)] = &m;
    if (listening_) {
      grid_ids_.push_back(id);
      points.push_back(m.p_W);
    }
  }
  if (listening_) grid_.build(points);
}

void InMemoryBus::remove(int id) {
  states_.erase(id);
  pending_states_.erase(id);
  pending_state_ids_.erase(std::remove(pending_state_ids_.begin(), pending_state_ids_.end(), id), pending_state_ids_.end());
  state_history_.erase(id);
  index();
}

Inbox InMemoryBus::inbox_for(int id, int leader) const {
  Inbox in;
  inbox_for(id, leader, nullptr, &in);
  return in;
}

void InMemoryBus::candidates(int id, const Interest& interest, std::vector<int>* out) const {
  thread_local std::vector<int> near;
  near.clear();
  if (listening_)
    grid_.within(interest.p_W, std::min(interest.radius_m, grid_.cell_m()),
                 [&](std::size_t i) { near.push_back(grid_ids_[i]); });
  std::sort(near.begin(), near.end());
  out->clear();
  std::set_union(near.begin(), near.end(), interest.ids.begin(), interest.ids.end(), std::back_inserter(*out));
  out->erase(std::remove(out->begin(), out->end(), id), out->end());
}

void InMemoryBus::inbox_for(int id, int leader, const Interest* interest, Inbox* in) const {
  in->reference = nullptr;
  in->states.clear();
  thread_local std::vector<int> ids;
  const bool some = interest && !interest->everyone();
  if (some) candidates(id, *interest, &ids);
  if (impaired()) {
    const std::int64_t k = next_step_;
    auto add = [&](int other, const std::deque<VehicleStateMsg>& h) {
      if (other == id || h.empty()) return;
      const std::int64_t s = net_->newest_visible(other, id, TopicClass::States, k);
      if (s >= h.front().step && s <= h.back().step) in->states.push_back(&h[static_cast<size_t>(s - h.front().step)]);
    };
    if (some) {
      for (const int other : ids)
        if (const auto h = state_history_.find(other); h != state_history_.end()) add(other, h->second);
    } else {
      for (const auto& [other, h] : state_history_) add(other, h);
    }
    const int author = author_for(id, leader);
    const auto r = ref_history_.find({id, author});
    if (r != ref_history_.end()) {
      const auto at = r->second.find(net_->newest_visible(author, id, TopicClass::References, k));
      if (at != r->second.end()) in->reference = &at->second;
    }
    return;
  }
  const auto it = refs_.find({id, author_for(id, leader)});
  if (it != refs_.end()) in->reference = &it->second;
  if (some) {
    for (const int other : ids)
      if (static_cast<size_t>(other) < by_id_.size() && by_id_[static_cast<size_t>(other)])
        in->states.push_back(by_id_[static_cast<size_t>(other)]);
    return;
  }
  for (const auto& [other, m] : states_)
    if (other != id) in->states.push_back(&m);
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
