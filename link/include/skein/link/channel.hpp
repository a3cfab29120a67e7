// A shared channel of finite capacity (docs/network.md, "A channel of finite capacity"): one
// medium that every datagram crossing it takes in turn, as every vehicle in range of one
// radio shares its airtime. FIFO at rate R (bit/s) behind a tail-drop queue of Q bytes:
//
//   airtime      s_i = 8 L_i / R                      (L_i: the datagram's IP bytes)
//   start        b_i = max(a_i, d_{i-1})              (a_i: its arrival; d: the previous departure)
//   departure    d_i = b_i + s_i                      (its last bit has left the medium)
//   backlog      B(a_i) = sum of L_j, j < i carried, with d_j > a_i   (queued or in service)
//   tail drop    when B(a_i) + L_i > Q: the datagram is dropped and takes no airtime.
//
// Under a load below R the delay is the airtime plus the wait behind what arrived just
// before; above R the backlog grows to Q and the excess is dropped, so the carried rate
// tends to R. A multicast datagram crosses once, whatever its number of receivers.
// Pure: times are what the caller says (seconds on any clock); skein-netem gives it real
// packets, and a scenario's `network: {rate_kbps, queue_kb}` the model's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

namespace skein {

struct ChannelConfig {
  double rate_bps = 0.0;       // R; 0: no capacity limit (the channel is not modelled)
  double queue_bytes = 65536;  // Q: what may wait or be in service at once
  bool limited() const { return rate_bps > 0; }
  /// Throws std::invalid_argument naming `where` and the value.
  void validate(const std::string& where) const;
};

/// What crossed the channel so far.
struct ChannelCounts {
  std::int64_t offered = 0, carried = 0, dropped = 0;  // datagrams
  std::int64_t offered_bytes = 0, carried_bytes = 0, dropped_bytes = 0;
  double busy_s = 0.0;            // airtime of what was carried
  std::size_t peak_backlog_bytes = 0;
};

class Channel {
 public:
  explicit Channel(const ChannelConfig& c);
  /// A datagram of `bytes` arrives at t_s (non-decreasing between calls): the time its
  /// last bit leaves the medium, or nullopt when the queue is full (tail drop).
  std::optional<double> offer(double t_s, std::size_t bytes);
  /// Bytes queued or in service at t_s (t_s not before the last offer).
  std::size_t backlog_bytes(double t_s);
  /// The airtime of a datagram of `bytes`.
  double airtime_s(std::size_t bytes) const { return 8.0 * static_cast<double>(bytes) / c_.rate_bps; }
  const ChannelCounts& counts() const { return n_; }
  const ChannelConfig& config() const { return c_; }

 private:
  void settle(double t_s);  // forgets what has departed by t_s
  ChannelConfig c_;
  ChannelCounts n_;
  struct InFlight {
    double departs_s;
    std::size_t bytes;
  };
  std::deque<InFlight> in_flight_;
  std::size_t backlog_ = 0;
  double free_at_s_ = -1e300;  // the last departure
};

}  // namespace skein
