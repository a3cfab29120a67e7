#include "skein/link/channel.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace skein {

void ChannelConfig::validate(const std::string& where) const {
  if (!std::isfinite(rate_bps) || rate_bps < 0)
    throw std::invalid_argument(where + ": rate " + std::to_string(rate_bps) + " bit/s must be finite and >= 0");
  if (limited() && (!std::isfinite(queue_bytes) || queue_bytes < 1500))
    throw std::invalid_argument(where + ": queue " + std::to_string(queue_bytes) +
                                " bytes must hold at least one 1500-byte datagram");
}

Channel::Channel(const ChannelConfig& c) : c_(c) { c_.validate("channel"); }

void Channel::settle(double t_s) {
  while (!in_flight_.empty() && in_flight_.front().departs_s <= t_s) {
    backlog_ -= in_flight_.front().bytes;
    in_flight_.pop_front();
  }
}

std::size_t Channel::backlog_bytes(double t_s) {
  settle(t_s);
  return backlog_;
}

std::optional<double> Channel::offer(double t_s, std::size_t bytes) {
  ++n_.offered;
  n_.offered_bytes += static_cast<std::int64_t>(bytes);
  if (!c_.limited()) {
    ++n_.carried;
    n_.carried_bytes += static_cast<std::int64_t>(bytes);
    return t_s;
  }
  settle(t_s);
  if (static_cast<double>(backlog_ + bytes) > c_.queue_bytes) {
    ++n_.dropped;
    n_.dropped_bytes += static_cast<std::int64_t>(bytes);
    return std::nullopt;
  }
  const double s = airtime_s(bytes);
  free_at_s_ = std::max(t_s, free_at_s_) + s;
  in_flight_.push_back({free_at_s_, bytes});
  backlog_ += bytes;
  n_.peak_backlog_bytes = std::max(n_.peak_backlog_bytes, backlog_);
  ++n_.carried;
  n_.carried_bytes += static_cast<std::int64_t>(bytes);
  n_.busy_s += s;
  return free_at_s_;
}

}  // namespace skein
