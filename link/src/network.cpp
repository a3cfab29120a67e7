#include "skein/link/network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace skein {
namespace {

void require(bool ok, const std::string& msg) {
  if (!ok) throw std::invalid_argument(msg);
}

bool has(const std::vector<int>& ids, int id) { return ids.empty() || std::find(ids.begin(), ids.end(), id) != ids.end(); }

std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

const char* to_string(TopicClass c) { return c == TopicClass::States ? "states" : "references"; }

double Impairment::mean_loss() const {
  if (!bursty) return loss;
  const double pb = p_good_to_bad / (p_good_to_bad + p_bad_to_good);  // stationary P(bad)
  return pb * loss_bad + (1.0 - pb) * loss_good;
}

void Impairment::validate(const std::string& w) const {
  auto prob = [&](double v, const char* k) {
    require(std::isfinite(v) && v >= 0 && v <= 1, w + "." + k + ": must be in [0, 1]");
  };
  require(std::isfinite(delay_s) && delay_s >= 0 && delay_s <= 10, w + ".delay_ms: must be in [0, 10000]");
  require(std::isfinite(jitter_s) && jitter_s >= 0 && jitter_s <= 10, w + ".jitter_ms: must be in [0, 10000]");
  prob(loss, "loss");
  prob(p_good_to_bad, "bursty.p_good_to_bad");
  prob(p_bad_to_good, "bursty.p_bad_to_good");
  prob(loss_good, "bursty.loss_good");
  prob(loss_bad, "bursty.loss_bad");
  prob(duplicate, "duplicate");
  require(!bursty || p_good_to_bad + p_bad_to_good > 0, w + ".bursty: p_good_to_bad + p_bad_to_good must be > 0");
  require(!bursty || loss == 0, w + ".loss: give either loss or bursty, not both");
}

bool NetworkParams::any() const {
  if (all.any() || !partitions.empty() || channel.limited()) return true;
  for (const LinkRule& r : links)
    if (r.impairment.any()) return true;
  return false;
}

double NetworkParams::max_delay_s() const {
  double m = all.max_delay_s();
  for (const LinkRule& r : links) m = std::max(m, r.impairment.max_delay_s());
  // A datagram is carried only when the backlog and itself fit in the queue: it leaves
  // within the queue's airtime.
  return m + (channel.limited() ? 8.0 * channel.queue_bytes / channel.rate_bps : 0.0);
}

void NetworkParams::validate(double) const {
  all.validate("network");
  for (size_t i = 0; i < links.size(); ++i) links[i].impairment.validate("network.links[" + std::to_string(i) + "]");
  if (channel.limited()) channel.validate("network");
  require(max_delay_s() <= 10.0,
          "network: the largest delay (delay + jitter, 4 sigma if normal, and a full channel queue's wait, "
          "queue_kb x 8 / rate_kbps) must be <= 10 s");
  for (size_t i = 0; i < partitions.size(); ++i) {
    const Partition& p = partitions[i];
    const std::string w = "network.partitions[" + std::to_string(i) + "]";
    require(std::isfinite(p.start_s) && std::isfinite(p.end_s) && p.start_s >= 0 && p.end_s > p.start_s,
            w + ": needs 0 <= start_s < end_s");
    require(!p.a.empty() && !p.b.empty(), w + ": needs two non-empty groups a and b");
    for (int id : p.a) require(std::find(p.b.begin(), p.b.end(), id) == p.b.end(), w + ": vehicle " + std::to_string(id) + " is in both groups");
  }
}

Network::Network(const NetworkParams& p, double dt, Traffic traffic)
    : p_(p), dt_(dt), traffic_(std::move(traffic)), active_(p.any() || traffic_.holds_back()) {
  window_ = window_for(p, dt);
  if (p.channel.limited()) {
    if (traffic_.states.empty() || traffic_.state_bytes == 0)
      throw std::logic_error("Network: a channel of finite capacity needs the traffic that crosses it");
    channel_.emplace(p.channel);
  }
}

std::int64_t Network::window_for(const NetworkParams& p, double dt) {
  return static_cast<std::int64_t>(std::ceil(p.max_delay_s() / dt - 1e-9)) + 1;
}

bool Network::sent(TopicClass c, std::int64_t s) const {
  const int period = c == TopicClass::States ? traffic_.state_period_steps : traffic_.reference_period_steps;
  return period <= 1 || s % period == 0;
}

std::int64_t Traffic::state_bytes_per_sent_step(bool multicast) const {
  std::int64_t copies = 0;
  for (const Sender& v : states) copies += multicast ? 1 : static_cast<std::int64_t>(v.readers.size()) + monitors;
  return copies * static_cast<std::int64_t>(state_bytes);
}

std::int64_t Traffic::reference_bytes_per_sent_step(bool multicast) const {
  const auto n = static_cast<std::int64_t>(followers.size());
  if (n == 0) return 0;
  const std::int64_t copies = trajectory ? (multicast ? 1 : n + monitors) : n * (multicast ? 1 : 1 + monitors);
  return copies * static_cast<std::int64_t>(reference_bytes);
}

std::int64_t Traffic::offered_bytes(std::int64_t last, bool multicast) const {
  const auto sent_steps = [&](int period) { return last < 0 ? 0 : last / std::max(1, period) + 1; };
  return sent_steps(state_period_steps) * state_bytes_per_sent_step(multicast) +
         sent_steps(reference_period_steps) * reference_bytes_per_sent_step(multicast);
}

double Traffic::offered_kbit_per_s(double dt_s, bool multicast) const {
  const double per_s = static_cast<double>(state_bytes_per_sent_step(multicast)) / (std::max(1, state_period_steps) * dt_s) +
                       static_cast<double>(reference_bytes_per_sent_step(multicast)) /
                           (std::max(1, reference_period_steps) * dt_s);
  return 8e-3 * per_s;
}

void Network::settle_channel(std::int64_t s) {
  Channel& ch = *channel_;
  for (; channel_upto_ <= s; ++channel_upto_) {
    const std::int64_t j = channel_upto_;
    const double t = static_cast<double>(j) * dt_;
    const auto put = [&](std::vector<double>* fates, std::optional<double> departs) {
      if (static_cast<std::int64_t>(fates->size()) < j) fates->resize(static_cast<std::size_t>(j), 0.0);
      fates->push_back(departs ? *departs - t : -1.0);
    };
    const auto copies_for_monitors = [&](std::size_t bytes) {
      if (!p_.multicast)
        for (int m = 0; m < traffic_.monitors; ++m) ch.offer(t, bytes);
    };
    if (sent(TopicClass::States, j))
      for (const Traffic::Sender& v : traffic_.states) {
        const std::size_t L = traffic_.state_bytes;
        const std::optional<double> once = p_.multicast ? ch.offer(t, L) : std::nullopt;
        for (int r : v.readers) put(&state_fates_[{v.id, r}], p_.multicast ? once : ch.offer(t, L));
        copies_for_monitors(L);
      }
    if (sent(TopicClass::References, j) && !traffic_.followers.empty()) {
      const std::size_t L = traffic_.reference_bytes;
      // A trajectory is one sample for every follower; a reference has one follower (and a
      // monitor) reading it.
      const std::optional<double> once = traffic_.trajectory && p_.multicast ? ch.offer(t, L) : std::nullopt;
      for (int f : traffic_.followers) {
        put(&reference_fates_[f], traffic_.trajectory && p_.multicast ? once : ch.offer(t, L));
        if (!traffic_.trajectory) copies_for_monitors(L);
      }
      if (traffic_.trajectory) copies_for_monitors(L);
    }
  }
}

const ChannelCounts* Network::channel_counts(std::int64_t step) {
  if (!channel_) return nullptr;
  settle_channel(step);
  return &channel_->counts();
}

double Network::channel_s(int from, int to, TopicClass c, std::int64_t s) {
  settle_channel(s);
  const std::vector<double>* fates = nullptr;
  if (c == TopicClass::States) {
    const auto it = state_fates_.find({from, to});
    if (it != state_fates_.end()) fates = &it->second;
  } else {
    const auto it = reference_fates_.find(to);
    if (it != reference_fates_.end()) fates = &it->second;
  }
  // A link the wire has no reader on (a state nobody reads there) costs nothing here.
  if (!fates || s >= static_cast<std::int64_t>(fates->size())) return 0.0;
  return (*fates)[static_cast<std::size_t>(s)];
}

const Impairment& Network::impairment(int from, int to, TopicClass c) const { return p_.impairment(from, to, c); }

const Impairment& NetworkParams::impairment(int from, int to, TopicClass c) const {
  const Impairment* imp = &all;
  for (const LinkRule& r : links)
    if (has(r.from, from) && has(r.to, to) &&
        (r.classes.empty() || std::find(r.classes.begin(), r.classes.end(), c) != r.classes.end()))
      imp = &r.impairment;
  return *imp;
}

double Network::u(int from, int to, TopicClass c, std::int64_t s, int draw) const {
  std::uint64_t z = p_.seed * 0x9E3779B97F4A7C15ull;
  for (std::uint64_t v : {static_cast<std::uint64_t>(from) + 1, static_cast<std::uint64_t>(to) + 1,
                          static_cast<std::uint64_t>(c) + 1, static_cast<std::uint64_t>(s) + 1,
                          static_cast<std::uint64_t>(draw) + 1})
    z = mix(z ^ (v * 0xD1B54A32D192ED03ull));
  return (static_cast<double>(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

Network::Link& Network::link(int from, int to, TopicClass c) {
  auto [it, fresh] = links_.try_emplace(std::make_tuple(from, to, c));
  if (fresh) it->second.imp = &impairment(from, to, c);
  return it->second;
}

std::int64_t Network::visible_step(int from, int to, TopicClass c, std::int64_t s) {
  if (s < 0) return -1;
  if (!active_) return s + 1;
  Link& L = link(from, to, c);
  const Impairment& m = *L.imp;
  for (std::int64_t j = static_cast<std::int64_t>(L.visible.size()); j <= s; ++j) {
    const double t = static_cast<double>(j) * dt_;
    bool lost = false;
    for (const Partition& p : p_.partitions)
      if (t >= p.start_s && t < p.end_s &&
          ((has(p.a, from) && has(p.b, to)) || (has(p.b, from) && has(p.a, to))) &&
          !p.a.empty() && !p.b.empty())
        lost = true;
    double p_loss = m.loss;
    if (m.bursty) {
      L.bad = L.bad ? u(from, to, c, j, 0) >= m.p_bad_to_good : u(from, to, c, j, 0) < m.p_good_to_bad;
      p_loss = L.bad ? m.loss_bad : m.loss_good;
    }
    lost = lost || u(from, to, c, j, 1) < p_loss || (traffic_.drop_unsent && !sent(c, j));
    double d = m.delay_s;
    if (m.jitter_s > 0) {
      double x = 2.0 * u(from, to, c, j, 2) - 1.0;
      if (m.jitter_normal)
        x = std::sqrt(-2.0 * std::log(u(from, to, c, j, 2))) * std::cos(2.0 * M_PI * u(from, to, c, j, 3));
      d = std::max(0.0, d + m.jitter_s * x);
    }
    if (channel_ && !lost) {
      const double on_channel = channel_s(from, to, c, j);
      if (on_channel < 0)
        lost = true;
      else
        d += on_channel;
    }
    std::int64_t v = j + std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(d / dt_ - 1e-9)));
    if (lost) {
      L.visible.push_back(-1);
      continue;
    }
    if (!m.reorder) v = std::max(v, L.last_visible);
    L.last_visible = v;
    L.visible.push_back(static_cast<std::int32_t>(v - j));
  }
  const std::int32_t off = L.visible[static_cast<size_t>(s)];
  return off < 0 ? -1 : s + off;
}

std::int64_t Network::newest_visible(int from, int to, TopicClass c, std::int64_t k) {
  Link& L = link(from, to, c);
  // Every sample older than the window is visible by now: keep the newest delivered one.
  const std::int64_t lo = std::max<std::int64_t>(0, k - window_);
  for (; L.settled_upto < lo; ++L.settled_upto)
    if (visible_step(from, to, c, L.settled_upto) >= 0) L.settled_newest = L.settled_upto;
  for (std::int64_t s = k - 1; s >= lo; --s) {
    const std::int64_t v = visible_step(from, to, c, s);
    if (v >= 0 && v <= k) return s;
  }
  return L.settled_newest;
}

}  // namespace skein
