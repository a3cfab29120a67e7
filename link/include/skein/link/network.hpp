// The network between vehicles as a seeded, deterministic impairment model (docs/network.md):
// what happens to the sample that vehicle `from` publishes at step s for vehicle `to`, on
// one topic class. The same model runs in `skein sim` (the in-memory bus delivers each
// sample at its drawn time) and in `skein-agent` (the receiving side holds a sample until
// then), so one scenario file is the same experiment in both.
//
// Per link (from, to, class), per sample s, in order of s:
//   partition:  dropped while t_s = s dt lies in a window that separates from and to;
//   loss:       independent with probability p, or Gilbert-Elliott: a two-state chain
//               good -> bad with p_gb, bad -> good with p_bg (per sample), loss
//               probability loss_good / loss_bad in each state;
//   delay:      d = delay + jitter x, x ~ U(-1, 1) or N(0, 1) (truncated at d >= 0);
//   visible:    v(s) = s + max(1, ceil(d / dt)): samples of step s are first read at step
//               v(s) (one step without delay: the lockstep rule); delays are quantized to
//               control steps; without reordering, v(s) = max(v(s), v(s') for earlier s');
//   duplicate:  a second copy changes nothing a receiver reads (the newest-step rule), so
//               duplication is accepted and validated but has no effect here; skein-netem
//               does not duplicate either.
// At step k the receiver reads, per link, the newest sample s < k with v(s) <= k.
// Draws come from a counter-based hash of (seed, from, to, class, s, draw), so a fate does
// not depend on who asks first or in which order the links are asked.
//
// What the vehicles send (Traffic, made from the scenario: Scenario::traffic()) adds two
// parts that depend on it:
//   send periods: with dds.state_period_steps / reference_period_steps P > 1, only the
//               samples of steps s = 0, P, 2P, ... are sent, and offered to the channel; in
//               skein sim and lockstep the others are never read (in real time the outbox
//               holds them back itself, and also sends at once on a change, which the model
//               does not);
//   channel:    network.rate_kbps R (network.queue_kb Q, network.delivery): every sample
//               sent at step s crosses one shared FIFO medium (channel.hpp) at t = s dt, in
//               vehicle order, a state before its vehicle's references, each datagram its
//               serialized size plus 84 B of headers (wire_bytes.hpp); unicast sends one
//               copy per reader (its vehicles and one monitor), multicast one for all. A
//               copy the queue drops is lost on its link; one carried adds its wait and
//               airtime, d_channel = departure - t, to the link's drawn delay. The channel
//               carries the data of every vehicle of the scenario every sent step (a lost
//               one's too), and no discovery: start-up is the wire's alone.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "skein/link/channel.hpp"

namespace skein {

enum class TopicClass : std::uint8_t { States = 0, References = 1 };
const char* to_string(TopicClass c);

struct Impairment {
  double delay_s = 0.0;
  double jitter_s = 0.0;
  bool jitter_normal = false;  // false: uniform in [-jitter, jitter]; true: normal, sigma = jitter
  bool reorder = false;        // false: FIFO per link
  double loss = 0.0;           // independent loss probability (when not bursty)
  bool bursty = false;         // Gilbert-Elliott instead of independent loss
  double p_good_to_bad = 0.0, p_bad_to_good = 1.0, loss_good = 0.0, loss_bad = 1.0;
  double duplicate = 0.0;       // no effect on what is read (see above)
  bool any() const { return delay_s > 0 || jitter_s > 0 || loss > 0 || bursty; }
  /// The largest delay it can draw (normal jitter: 4 sigma).
  double max_delay_s() const { return delay_s + (jitter_normal ? 4.0 : 1.0) * jitter_s; }
  /// Gilbert-Elliott stationary loss rate (or p).
  double mean_loss() const;
  void validate(const std::string& where) const;  // throws std::invalid_argument
};

struct LinkRule {
  std::vector<int> from, to;             // empty: every vehicle
  std::vector<TopicClass> classes;       // empty: every class
  Impairment impairment;
};

struct Partition {
  double start_s = 0.0, end_s = 0.0;
  std::vector<int> a, b;  // samples between a vehicle of a and one of b are dropped
};

struct NetworkParams {
  Impairment all;                 // every link, unless a rule matches
  std::vector<LinkRule> links;    // the last matching rule wins
  std::vector<Partition> partitions;
  ChannelConfig channel;          // network.rate_kbps, queue_kb: one shared medium (unlimited by default)
  bool multicast = false;         // network.delivery: multicast (a sample crosses the channel once)
  std::uint64_t seed = 1;
  bool any() const;
  /// The largest delay a sample can meet: the links' draws, and a full channel queue's wait.
  double max_delay_s() const;
  /// The impairment of the link (the last matching rule, else `all`).
  const Impairment& impairment(int from, int to, TopicClass c) const;
  void validate(double control_dt_s) const;  // throws std::invalid_argument naming the key
};

/// What the vehicles send each control step, as the model needs it (see above).
struct Traffic {
  int state_period_steps = 1;      // the send periods: what the channel is offered, and with
  int reference_period_steps = 1;  // drop_unsent what is ever read
  bool drop_unsent = true;         // the model holds back what is not sent (skein sim, lockstep);
                                   // false in real time, whose outbox does it on the wire
  struct Sender {
    int id;
    std::vector<int> readers;  // the vehicles that read its state, ascending
  };
  std::vector<Sender> states;    // every vehicle of the scenario, ascending
  std::vector<int> followers;    // the vehicles that read references, ascending
  bool trajectory = false;       // one leader's trajectory for every follower, else one reference each
  std::size_t state_bytes = 0;   // one datagram's IP bytes
  std::size_t reference_bytes = 0;
  int monitors = 1;              // readers of every sample beyond the vehicles
  /// Whether the model itself holds samples back (the send periods in skein sim and lockstep).
  bool holds_back() const { return drop_unsent && (state_period_steps > 1 || reference_period_steps > 1); }
  /// The bytes offered to the channel by steps 0..last (the channel's counts, in closed
  /// form: per sent step, each state once under multicast, else once per reader and
  /// monitor; one trajectory once, else per follower and monitor; a reference per follower,
  /// plus its monitors' copies under unicast).
  std::int64_t offered_bytes(std::int64_t last, bool multicast) const;
  /// What steady flight offers, in kbit/s at control period dt_s: the rate a channel must
  /// exceed to carry this swarm's data (start-up's discovery comes on top, on the wire).
  double offered_kbit_per_s(double dt_s, bool multicast) const;

 private:
  std::int64_t state_bytes_per_sent_step(bool multicast) const;
  std::int64_t reference_bytes_per_sent_step(bool multicast) const;
};

class Network {
 public:
  /// traffic: what is sent; needed (and validated) when the channel is limited.
  Network(const NetworkParams& p, double control_dt_s, Traffic traffic = {});
  bool active() const { return active_; }
  /// The step from which the sample of step s on the link is read; -1: never (lost).
  std::int64_t visible_step(int from, int to, TopicClass c, std::int64_t s);
  /// The newest s < k with visible_step(s) <= k (what the receiver holds at step k: it
  /// keeps the last sample it got); -1: none yet. k must not decrease between calls on a link.
  std::int64_t newest_visible(int from, int to, TopicClass c, std::int64_t k);
  /// How many steps back a sample can still arrive from (max delay in steps + 1).
  std::int64_t window() const { return window_; }
  /// The same for the parameters alone, without making a model.
  static std::int64_t window_for(const NetworkParams& p, double control_dt_s);
  const Impairment& impairment(int from, int to, TopicClass c) const;
  /// The channel's counts once every datagram of the steps through `step` is offered
  /// (nullptr: no channel of finite capacity).
  const ChannelCounts* channel_counts(std::int64_t step);

 private:
  struct Link {
    const Impairment* imp = nullptr;
    std::vector<std::int32_t> visible;  // per step: visible step - s, or -1 lost
    bool bad = false;
    std::int64_t last_visible = -1;
    std::int64_t settled_upto = 0, settled_newest = -1;  // newest_visible's memo
  };
  Link& link(int from, int to, TopicClass c);
  double u(int from, int to, TopicClass c, std::int64_t s, int draw) const;
  bool sent(TopicClass c, std::int64_t s) const;
  /// The channel's wait and airtime for the copy of step s on the link (-1: dropped). A
  /// reference's is keyed by its follower only (whoever leads sends it).
  double channel_s(int from, int to, TopicClass c, std::int64_t s);
  void settle_channel(std::int64_t s);  // every sent datagram of the steps up to s offered
  NetworkParams p_;
  double dt_;
  Traffic traffic_;
  bool active_;
  std::int64_t window_;
  std::map<std::tuple<int, int, TopicClass>, Link> links_;
  std::optional<Channel> channel_;
  std::int64_t channel_upto_ = 0;  // the steps before it are offered
  std::map<std::pair<int, int>, std::vector<double>> state_fates_;  // (from, to): per step, s on the channel or -1
  std::map<int, std::vector<double>> reference_fates_;              // follower: per step
};

}  // namespace skein
