#include "skein/link/gathering.hpp"

#include <algorithm>
#include <string>

namespace skein {

Gathering::Gathering(const std::vector<int>& ids, GatherRule rule) : rule_(rule) {
  rule_.validate();
  for (int id : ids) members_.push_back(Member{id});
  std::sort(members_.begin(), members_.end(), [](const Member& a, const Member& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < members_.size(); ++i)
    if (members_[i].id == members_[i - 1].id)
      throw std::invalid_argument("vehicle " + std::to_string(members_[i].id) + " is twice in the relay's set");
}

void Gathering::arrived(int id, std::int64_t now_ns) {
  const auto it = std::lower_bound(members_.begin(), members_.end(), id, [](const Member& m, int i) { return m.id < i; });
  if (it == members_.end() || it->id != id) return;
  it->heard_ns = now_ns;
  if (!it->waiting) {
    it->waiting = true;
    ++waiting_;
  }
  oldest_ns_ = std::min(oldest_ns_, now_ns);
}

std::int64_t Gathering::window_closes_ns() const { return waiting_ == 0 ? INT64_MAX : oldest_ns_ + rule_.window_ns; }

bool Gathering::due(std::int64_t now_ns) const {
  if (waiting_ == 0) return false;
  if (now_ns >= window_closes_ns()) return true;
  for (const Member& m : members_)
    if (!m.waiting && now_ns - m.heard_ns <= rule_.live_ns) return false;
  return true;
}

void Gathering::published(std::int64_t now_ns) {
  if (waiting_ == 0) return;
  ++(now_ns >= window_closes_ns() ? by_window_ : complete_);
  for (Member& m : members_) m.waiting = false;
  waiting_ = 0;
  oldest_ns_ = INT64_MAX;
}

}  // namespace skein
