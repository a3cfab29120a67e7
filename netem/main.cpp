// skein-netem: delay, jitter, loss and partitions on real UDP packets, for kernels without
// tc netem (docs/network.md, "On the wire"). A userspace delay line on a netfilter queue:
// an iptables rule (chain SKEIN_NETEM_<N>, jumped to from INPUT) in the chosen network
// namespace sends the
// interface's incoming UDP packets (optionally only those from --from) to queue N; each packet waits for its drawn delay before
// its verdict (accept), or is dropped. The rule has --queue-bypass: if this program dies,
// packets flow unimpaired, never stall. The chain is removed on every exit path this process controls
// (normal end, --duration, SIGINT/SIGTERM, errors).
//
//   delay d = delay + jitter x, x ~ U(-1, 1) (or N(0, 1) with --jitter-normal), d >= 0;
//   FIFO unless --reorder (a packet never leaves before an earlier one);
//   loss: independent (--loss p) or Gilbert-Elliott (--loss p --burst B: p_bg = 1/B,
//   p_gb = p p_bg / (1 - p), everything lost in the bad state); a --partition A:B window
//   (seconds after start) drops everything.
// --rate-kbps R makes the line one shared channel of finite capacity (link/channel.hpp): every
// packet that crosses it, from any sender, takes its airtime at R in arrival order behind a
// tail-drop queue of --queue-kb, then its drawn delay; the loss draws apply to what the
// channel carried. --output holds packets on their way out (OUTPUT) instead of in (INPUT):
// a congested radio queue that keeps charging its senders' sockets. --stats FILE writes what
// crossed the line (totals, each second, each RTPS sender) as JSON, every second and at exit.
// --probe N first sends N UDP probes through the line (to itself on the interface's
// address, 100 per second) and prints what the line actually added: loss and the
// percentiles of the one-way delay.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/netfilter.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libnetfilter_queue/libnetfilter_queue.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <queue>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "skein/link/channel.hpp"
#include "skein/link/rtps.hpp"
#include "skein/plant/random.hpp"
#include "skein/process/process.hpp"
#include "skein/process/shell.hpp"

namespace sp = skein::process;

namespace {

struct Options {
  std::string netns;            // empty: the current namespace
  std::string interface = "lo";
  std::string from;             // only packets from this source (address or CIDR); "": all
  int queue = 0;
  double delay_ms = 0, jitter_ms = 0, loss = 0, burst = 1;
  double rate_kbps = 0, queue_kb = 64;  // the shared channel (0: unlimited)
  bool output = false;                  // hold packets on OUTPUT instead of INPUT
  std::string stats;                    // JSON of what crossed the line; "": none
  bool jitter_normal = false, reorder = false;
  std::string partition;        // "A:B" seconds after start
  double duration_s = 0;        // 0: until SIGINT/SIGTERM
  int probe = 0;
  int probe_port = 0;           // 0: 40000 + queue
  std::uint64_t seed = 1;
  bool quiet = false;
};

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::string chain_name(int queue) { return "SKEIN_NETEM_" + std::to_string(queue); }

/// Runs iptables with the arguments; returns its exit status. quiet: its stderr discarded.
int iptables(std::vector<std::string> args, bool quiet = false) {
  args.insert(args.begin(), {"iptables", "-w"});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    if (quiet) {
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, 2);
    }
    execvp("iptables", argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const char* hook(const Options& o) { return o.output ? "OUTPUT" : "INPUT"; }

/// Removes the chain and its jump, from either hook (a crashed run may have used the other).
void remove_rules(const std::string& chain) {
  iptables({"-D", "INPUT", "-j", chain}, true);
  iptables({"-D", "OUTPUT", "-j", chain}, true);
  iptables({"-F", chain}, true);
  iptables({"-X", chain}, true);
}

struct Held {
  std::int64_t due_ns;
  std::int64_t order;  // arrival order: FIFO holds many packets to one due time, and a heap
                       // alone would release those in any order (a reordering not drawn)
  std::uint32_t id;
  bool operator>(const Held& o) const { return due_ns != o.due_ns ? due_ns > o.due_ns : order > o.order; }
};

class DelayLine {
 public:
  explicit DelayLine(const Options& o) : o_(o), rng_(o.seed), channel_(channel_config(o)) {
    if (o.burst > 1 && o.loss > 0) {
      p_bg_ = 1.0 / o.burst;
      p_gb_ = o.loss * p_bg_ / (1.0 - o.loss);
    }
    if (!o.partition.empty()) {
      const auto c = o.partition.find(':');
      part_a_ = std::stod(o.partition.substr(0, c));
      part_b_ = std::stod(o.partition.substr(c + 1));
    }
    t0_ = now_ns();
  }
  /// A packet of `bytes` (IP) arrived: its verdict time, or -1 to drop it.
  std::int64_t decide(std::size_t bytes) {
    const std::int64_t now = now_ns();
    ++seen_;
    const double t = static_cast<double>(now - t0_) * 1e-9;
    // The channel first: a datagram the radio carried spent its airtime whatever the
    // receiver then makes of it; one it could not queue never leaves.
    const std::optional<double> sent = channel_.offer(t, bytes);
    if (!sent) return -1;
    const std::int64_t left = t0_ + static_cast<std::int64_t>(*sent * 1e9);
    bool lost = part_b_ > part_a_ && t >= part_a_ && t < part_b_;
    if (p_bg_ > 0) {
      bad_ = bad_ ? rng_.uniform() >= p_bg_ : rng_.uniform() < p_gb_;
      lost = lost || bad_;
    } else {
      lost = lost || rng_.uniform() < o_.loss;
    }
    if (lost) {
      ++dropped_;
      return -1;
    }
    double d = o_.delay_ms;
    if (o_.jitter_ms > 0) d += o_.jitter_ms * (o_.jitter_normal ? rng_.normal() : 2.0 * rng_.uniform() - 1.0);
    std::int64_t due = left + static_cast<std::int64_t>(std::max(0.0, d) * 1e6);
    if (!o_.reorder) due = std::max(due, last_due_);
    last_due_ = due;
    return due;
  }
  std::int64_t seen() const { return seen_; }
  std::int64_t dropped() const { return dropped_; }  // by the loss draws and partitions
  const skein::Channel& channel() const { return channel_; }
  std::size_t channel_backlog() { return channel_.backlog_bytes(static_cast<double>(now_ns() - t0_) * 1e-9); }
  /// The airtime spent so far: what was carried, less what is still queued or in service.
  double busy_s() { return o_.rate_kbps > 0 ? channel_.counts().busy_s - channel_.airtime_s(channel_backlog()) : 0.0; }
  std::int64_t t0_ns() const { return t0_; }

 private:
  static skein::ChannelConfig channel_config(const Options& o) {
    skein::ChannelConfig c;
    c.rate_bps = o.rate_kbps * 1000;
    c.queue_bytes = o.queue_kb * 1000;
    return c;
  }
  Options o_;
  skein::plant::Rng rng_;
  skein::Channel channel_;
  double p_gb_ = 0, p_bg_ = 0, part_a_ = 0, part_b_ = 0;
  bool bad_ = false;
  std::int64_t t0_ = 0, last_due_ = 0, seen_ = 0, dropped_ = 0;
};

/// What crossed the line, for --stats: each second since the start, and each RTPS sender
/// (its participant's GUID prefix, the 12 bytes after "RTPS" and the version and vendor).
struct Tally {
  struct Second {
    std::int64_t datagrams = 0, bytes = 0, carried_bytes = 0, tail_dropped = 0, lost = 0;
    std::int64_t kind_bytes[skein::kRtpsKinds] = {};
    double busy_s = 0;
    std::size_t peak_backlog_bytes = 0;
  };
  struct Sender {
    std::int64_t datagrams = 0, bytes = 0;
  };
  std::vector<Second> seconds;
  std::map<std::string, Sender> senders;
  std::int64_t kind_datagrams[skein::kRtpsKinds] = {}, kind_bytes[skein::kRtpsKinds] = {};
  Second& at(std::int64_t since_start_ns) {
    const auto i = static_cast<std::size_t>(std::max<std::int64_t>(0, since_start_ns) / 1'000'000'000);
    if (seconds.size() <= i) seconds.resize(i + 1);
    return seconds[i];
  }
};

/// The IP length of a queued packet, its RTPS sender ("" when it is not RTPS) and what it
/// carries, from the bytes the queue copies (IPv4 header, UDP header, the RTPS message).
std::size_t packet_bytes(nfq_data* nfa, std::string* sender, skein::RtpsKind* kind) {
  unsigned char* p = nullptr;
  const int n = nfq_get_payload(nfa, &p);
  sender->clear();
  *kind = skein::RtpsKind::Other;
  if (n < 20 || !p) return static_cast<std::size_t>(std::max(0, n));
  const std::size_t ip_len = (static_cast<std::size_t>(p[2]) << 8) | p[3];
  const std::size_t ihl = static_cast<std::size_t>(p[0] & 0x0f) * 4;
  const std::size_t rtps = ihl + 8;
  if (static_cast<std::size_t>(n) >= rtps + 20 && std::memcmp(p + rtps, "RTPS", 4) == 0) {
    static const char* hex = "0123456789abcdef";
    for (std::size_t i = rtps + 8; i < rtps + 20; ++i) {
      sender->push_back(hex[p[i] >> 4]);
      sender->push_back(hex[p[i] & 15]);
    }
    *kind = skein::rtps_kind(p + rtps, static_cast<std::size_t>(n) - rtps);
  }
  return ip_len;
}
// The headers and enough of the RTPS message to find what it carries: a state's DATA comes
// first, but discovery's packets lead with INFO_TS/INFO_DST and may pack several.
constexpr int kCopyBytes = 512;

struct Context {
  DelayLine* line;
  nfq_q_handle* qh;
  std::priority_queue<Held, std::vector<Held>, std::greater<Held>> held;
  Tally tally;
  std::string sender;  // scratch
};

int on_packet(nfq_q_handle* qh, nfgenmsg*, nfq_data* nfa, void* data) {
  auto* ctx = static_cast<Context*>(data);
  const nfqnl_msg_packet_hdr* ph = nfq_get_msg_packet_hdr(nfa);
  if (!ph) return 0;
  const std::uint32_t id = ntohl(ph->packet_id);
  skein::RtpsKind kind = skein::RtpsKind::Other;
  const std::size_t bytes = packet_bytes(nfa, &ctx->sender, &kind);
  const skein::ChannelCounts before = ctx->line->channel().counts();
  const std::int64_t due = ctx->line->decide(bytes);
  const skein::ChannelCounts& after = ctx->line->channel().counts();
  Tally::Second& sec = ctx->tally.at(now_ns() - ctx->line->t0_ns());
  ++sec.datagrams;
  sec.bytes += static_cast<std::int64_t>(bytes);
  const auto k = static_cast<std::size_t>(kind);
  sec.kind_bytes[k] += static_cast<std::int64_t>(bytes);
  ++ctx->tally.kind_datagrams[k];
  ctx->tally.kind_bytes[k] += static_cast<std::int64_t>(bytes);
  sec.busy_s += after.busy_s - before.busy_s;
  sec.peak_backlog_bytes = std::max(sec.peak_backlog_bytes, ctx->line->channel_backlog());
  Tally::Sender& who = ctx->tally.senders[ctx->sender];
  ++who.datagrams;
  who.bytes += static_cast<std::int64_t>(bytes);
  sec.carried_bytes += after.carried_bytes - before.carried_bytes;
  if (after.dropped > before.dropped) ++sec.tail_dropped;
  else if (due < 0) ++sec.lost;
  if (due < 0) return nfq_set_verdict(qh, id, NF_DROP, 0, nullptr);
  ctx->held.push(Held{due, ctx->line->seen(), id});
  return 0;
}

/// What the senders offered the line: the median second and the busiest ten seconds, in
/// kbit/s (the seconds before the first packet left out). On a channel, a median above its
/// rate is traffic it cannot carry whatever the queue.
struct Demand {
  double median_kbps = 0, busiest_10s_kbps = 0;
};
Demand demand(const Tally& t) {
  std::vector<double> kbps;
  for (const Tally::Second& s : t.seconds)
    if (s.bytes > 0 || !kbps.empty()) kbps.push_back(8e-3 * static_cast<double>(s.bytes));
  Demand d;
  if (kbps.empty()) return d;
  const std::size_t w = std::min<std::size_t>(10, kbps.size());
  for (std::size_t i = 0; i + w <= kbps.size(); ++i) {
    double sum = 0;
    for (std::size_t j = i; j < i + w; ++j) sum += kbps[j];
    d.busiest_10s_kbps = std::max(d.busiest_10s_kbps, sum / static_cast<double>(w));
  }
  std::nth_element(kbps.begin(), kbps.begin() + static_cast<std::ptrdiff_t>(kbps.size() / 2), kbps.end());
  d.median_kbps = kbps[kbps.size() / 2];
  return d;
}

/// --stats: what crossed the line so far, written to a temporary file and renamed, so a
/// reader never sees half of it.
void write_stats(const Options& o, DelayLine& line, const Tally& tally, double elapsed_s, std::int64_t overruns) {
  using nlohmann::json;
  const skein::ChannelCounts& c = line.channel().counts();
  json secs = json::array();
  for (std::size_t i = 0; i < tally.seconds.size(); ++i) {
    const Tally::Second& s = tally.seconds[i];
    json kinds = json::object();
    for (std::size_t k = 0; k < skein::kRtpsKinds; ++k) kinds[skein::kRtpsKindNames[k]] = s.kind_bytes[k];
    secs.push_back({{"t_s", i}, {"datagrams", s.datagrams}, {"bytes", s.bytes}, {"kind_bytes", kinds},
                    {"carried_bytes", s.carried_bytes},
                    {"tail_dropped", s.tail_dropped},
                    {"lost", s.lost}, {"airtime_s", s.busy_s},  // of what arrived in this second
                    {"peak_backlog_bytes", s.peak_backlog_bytes}});
  }
  json senders = json::array();
  for (const auto& [prefix, s] : tally.senders)
    senders.push_back({{"guid_prefix", prefix.empty() ? "not RTPS" : prefix}, {"datagrams", s.datagrams},
                       {"bytes", s.bytes}, {"bytes_per_s", elapsed_s > 0 ? static_cast<double>(s.bytes) / elapsed_s : 0.0}});
  const double span = std::max(elapsed_s, 1e-9);
  json kinds = json::object();
  for (std::size_t k = 0; k < skein::kRtpsKinds; ++k)
    kinds[skein::kRtpsKindNames[k]] = {{"datagrams", tally.kind_datagrams[k]},
                                       {"bytes", tally.kind_bytes[k]},
                                       {"kbit_per_s", 8e-3 * static_cast<double>(tally.kind_bytes[k]) / span}};
  const Demand d = demand(tally);
  json j = {{"hook", hook(o)},
            {"rate_kbps", o.rate_kbps},
            {"queue_kb", o.queue_kb},
            {"delay_ms", o.delay_ms},
            {"jitter_ms", o.jitter_ms},
            {"loss", o.loss},
            {"duration_s", elapsed_s},
            {"datagrams", c.offered},
            {"bytes", c.offered_bytes},
            {"bytes_per_s", static_cast<double>(c.offered_bytes) / span},
            {"kbit_per_s", 8e-3 * static_cast<double>(c.offered_bytes) / span},
            {"datagrams_per_s", static_cast<double>(c.offered) / span},
            {"tail_dropped", c.dropped},
            {"tail_dropped_bytes", c.dropped_bytes},
            {"lost", line.dropped()},
            {"utilisation", line.busy_s() / span},
            {"peak_backlog_bytes", c.peak_backlog_bytes},
            {"netlink_overruns", overruns},
            {"offered_kbit_per_s_median_second", d.median_kbps},
            {"offered_kbit_per_s_busiest_10s", d.busiest_10s_kbps},
            {"kinds", kinds},
            {"seconds", secs},
            {"senders", senders}};
  const std::string tmp = o.stats + ".tmp";
  {
    std::ofstream f(tmp);
    f << j.dump(1) << "\n";
  }
  std::filesystem::rename(tmp, o.stats);
}

std::vector<double> g_probe_ms;

int run(const Options& o) {
  if (!o.netns.empty()) {
    const std::string path = "/var/run/netns/" + o.netns;
    const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) {
      sp::log("cannot enter network namespace %s: %s", o.netns.c_str(), std::strerror(errno));
      return sp::kExitBadInput;
    }
    close(fd);
  }
  nfq_handle* h = nfq_open();
  if (!h) {
    sp::log("cannot open a netfilter queue handle (needs root and nfnetlink_queue): %s", std::strerror(errno));
    return sp::kExitError;
  }
  DelayLine line(o);
  Context ctx{&line, nullptr, {}, {}, {}};
  ctx.qh = nfq_create_queue(h, static_cast<std::uint16_t>(o.queue), &on_packet, &ctx);
  if (!ctx.qh) {
    sp::log("cannot bind netfilter queue %d (in use by another process?)", o.queue);
    nfq_close(h);
    return sp::kExitError;
  }
  // The headers and the start of the RTPS message: the IP length, the RTPS sender and what it carries, for --stats.
  nfq_set_mode(ctx.qh, NFQNL_COPY_PACKET, kCopyBytes);
  nfq_set_queue_maxlen(ctx.qh, 65536);
  // The kernel hands a queued packet to us by netlink: a burst larger than the socket's
  // buffer would be dropped there, unseen by the line, so the buffer is made large.
  nfnl_rcvbufsiz(nfq_nfnlh(h), 16u << 20);
  // One chain of our own, jumped to from INPUT (or OUTPUT): removed as a whole. By default
  // packets are held on their way in, not out: by then the sending socket has let go of them (loopback and veth
  // orphan a packet as they pass it on), as a kernel netem qdisc orphans what it delays.
  // Held on the way out, every delayed packet stayed charged to its sender's socket, whose
  // send buffer filled at a few hundred milliseconds of delay and blocked its writes: an
  // artefact of the line that no radio link has, unless it is the experiment (--output: a
  // radio whose queue is the senders' own).
  const std::string chain = chain_name(o.queue);
  remove_rules(chain);  // a crashed run of this queue
  std::vector<std::string> rule{"-A", chain, o.output ? "-o" : "-i", o.interface, "-p", "udp"};
  if (!o.from.empty()) rule.insert(rule.end(), {"-s", o.from});
  rule.insert(rule.end(), {"-j", "NFQUEUE", "--queue-num", std::to_string(o.queue), "--queue-bypass"});
  if (iptables({"-N", chain}) != 0 || iptables(rule) != 0 || iptables({"-I", hook(o), "-j", chain}) != 0) {
    remove_rules(chain);
    sp::log("iptables could not install the NFQUEUE rule on %s", o.interface.c_str());
    nfq_destroy_queue(ctx.qh);
    nfq_close(h);
    return sp::kExitError;
  }
  auto cleanup = [&] {
    remove_rules(chain);
    // Release what is still held: accepted now rather than lost with the queue.
    while (!ctx.held.empty()) {
      nfq_set_verdict(ctx.qh, ctx.held.top().id, NF_ACCEPT, 0, nullptr);
      ctx.held.pop();
    }
    nfq_destroy_queue(ctx.qh);
    nfq_close(h);
  };
  if (!o.quiet) {
    // Launchers wait for this line's " on <interface>" (sweep, three_hosts.sh, the image's
    // entry point): the hook and the channel come after it.
    char channel[96] = "";
    if (o.rate_kbps > 0) std::snprintf(channel, sizeof channel, ", channel %g kbit/s, queue %g kB", o.rate_kbps, o.queue_kb);
    sp::log("queue %d on %s%s%s%s%s: delay %.1f ms, jitter %.1f ms%s, loss %.3f%s%s%s%s", o.queue, o.interface.c_str(),
            o.netns.empty() ? "" : " in ", o.netns.c_str(), o.from.empty() ? "" : " from ", o.from.c_str(), o.delay_ms,
            o.jitter_ms, o.jitter_normal ? " (normal)" : "", o.loss, o.burst > 1 ? " bursty" : "",
            o.partition.empty() ? "" : (", partition " + o.partition + " s").c_str(),
            channel, o.output ? ", held on the way out" : "");
  }

  // The probe: UDP datagrams to ourselves through the interface, one-way delay measured.
  int probe_fd = -1;
  sockaddr_in dst{};
  std::int64_t next_probe = 0;
  int probes_sent = 0;
  if (o.probe > 0) {
    probe_fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    dst.sin_family = AF_INET;
    dst.sin_port = htons(static_cast<std::uint16_t>(o.probe_port ? o.probe_port : 40000 + o.queue));
    dst.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (probe_fd < 0 || bind(probe_fd, reinterpret_cast<sockaddr*>(&dst), sizeof dst) != 0) {
      sp::log("cannot bind the probe socket: %s", std::strerror(errno));
      cleanup();
      return sp::kExitError;
    }
    next_probe = now_ns() + 200'000'000;  // let the rule settle
  }
  std::int64_t overruns = 0;
  const std::int64_t end = o.duration_s > 0 ? now_ns() + static_cast<std::int64_t>(o.duration_s * 1e9) : 0;
  std::int64_t probe_done = 0;
  const int fd = nfq_fd(h);
  std::vector<char> buf(1 << 16);
  const std::int64_t started = now_ns();
  std::int64_t next_stats = started + 1'000'000'000;
  auto elapsed_s = [&] { return static_cast<double>(now_ns() - started) * 1e-9; };
  for (;;) {
    const std::int64_t now = now_ns();
    if (sp::stop_requested() || (end && now >= end)) break;
    if (!o.stats.empty() && now >= next_stats) {
      write_stats(o, line, ctx.tally, elapsed_s(), overruns);
      next_stats += 1'000'000'000;
    }
    while (!ctx.held.empty() && ctx.held.top().due_ns <= now) {
      nfq_set_verdict(ctx.qh, ctx.held.top().id, NF_ACCEPT, 0, nullptr);
      ctx.held.pop();
    }
    if (probe_fd >= 0) {
      if (probes_sent < o.probe && now >= next_probe) {
        const std::int64_t stamp = now_ns();
        (void)!sendto(probe_fd, &stamp, sizeof stamp, 0, reinterpret_cast<sockaddr*>(&dst), sizeof dst);
        ++probes_sent;
        next_probe += 10'000'000;
        if (probes_sent == o.probe) probe_done = now + static_cast<std::int64_t>((o.delay_ms + 4 * o.jitter_ms + 500) * 1e6);
      }
      std::int64_t stamp = 0;
      while (recv(probe_fd, &stamp, sizeof stamp, 0) == sizeof stamp)
        g_probe_ms.push_back(static_cast<double>(now_ns() - stamp) * 1e-6);
      if (probe_done && now >= probe_done) {
        std::vector<double> v = g_probe_ms;
        std::sort(v.begin(), v.end());
        auto pct = [&](double p) { return v.empty() ? NAN : v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))]; };
        std::printf("probe: sent %d received %zu loss %.4f one-way ms p50 %.3f p90 %.3f p99 %.3f max %.3f\n", o.probe,
                    v.size(), 1.0 - static_cast<double>(v.size()) / o.probe, pct(0.5), pct(0.9), pct(0.99),
                    v.empty() ? NAN : v.back());
        std::fflush(stdout);
        close(probe_fd);
        probe_fd = -1;
        if (!end) break;  // a probe-only run ends here
      }
    }
    std::int64_t wait_ns = 50'000'000;
    if (!ctx.held.empty()) wait_ns = std::min(wait_ns, ctx.held.top().due_ns - now);
    if (probe_fd >= 0) wait_ns = std::min(wait_ns, std::max<std::int64_t>(0, next_probe - now));
    pollfd pfd[2] = {{fd, POLLIN, 0}, {probe_fd, POLLIN, 0}};
    // Millisecond poll plus a short spin for sub-millisecond verdicts.
    const int ms = static_cast<int>(std::max<std::int64_t>(0, wait_ns) / 1'000'000);
    if (poll(pfd, probe_fd >= 0 ? 2 : 1, ms) > 0 && (pfd[0].revents & POLLIN)) {
      for (;;) {
        const ssize_t n = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
        if (n < 0 && errno == ENOBUFS) {  // the kernel could not hand us packets: lost unseen
          ++overruns;
          continue;
        }
        if (n <= 0) break;
        nfq_handle_packet(h, buf.data(), static_cast<int>(n));
      }
    }
  }
  if (!o.stats.empty()) write_stats(o, line, ctx.tally, elapsed_s(), overruns);
  const Demand d = demand(ctx.tally);
  if (!o.quiet) {
    const skein::ChannelCounts& c = line.channel().counts();
    const double span = std::max(elapsed_s(), 1e-9);
    sp::log("done: %lld packets, %lld dropped (%.2f%%); netlink overruns %lld; %.1f kbit/s, %.0f datagrams/s",
            static_cast<long long>(line.seen()), static_cast<long long>(line.dropped() + c.dropped),
            line.seen() ? 100.0 * static_cast<double>(line.dropped() + c.dropped) / static_cast<double>(line.seen()) : 0.0,
            static_cast<long long>(overruns), 8e-3 * static_cast<double>(c.offered_bytes) / span,
            static_cast<double>(c.offered) / span);
    if (o.rate_kbps > 0)
      sp::log("channel: %lld tail-dropped (%.2f%%), utilisation %.3f, peak backlog %zu bytes; offered %.0f kbit/s "
              "(median second), %.0f at its busiest 10 s",
              static_cast<long long>(c.dropped),
              c.offered ? 100.0 * static_cast<double>(c.dropped) / static_cast<double>(c.offered) : 0.0,
              line.busy_s() / span, c.peak_backlog_bytes, d.median_kbps, d.busiest_10s_kbps);
  }
  // A finding about the experiment, said even when quiet.
  if (o.rate_kbps > 0 && d.median_kbps > o.rate_kbps)
    sp::log("the channel cannot carry this traffic: its median second offered %.0f kbit/s, %.0f%% of the "
            "channel's %g kbit/s; it needs at least that (or smaller and rarer messages: docs/network.md)",
            d.median_kbps, 100.0 * d.median_kbps / o.rate_kbps, o.rate_kbps);
  cleanup();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-netem: delay, jitter, loss, partitions and a shared channel of finite capacity on real UDP\n"
               "packets through a netfilter queue (for kernels without tc netem). Needs root. Exit status: 0 done, 2 bad input, 3 error, 130 stopped."};
  Options o;
  app.add_option("--netns", o.netns, "Network namespace to impair (ip netns name); default: this one");
  app.add_option("--interface", o.interface, "Interface whose incoming UDP packets are impaired")->capture_default_str();
  app.add_option("--from", o.from, "Only packets from this source address (or CIDR): one link's impairment");
  app.add_option("--queue", o.queue, "Netfilter queue number (one per running skein-netem)")
      ->check(CLI::Range(0, 65535))->capture_default_str();
  app.add_option("--delay-ms", o.delay_ms, "One-way delay added, ms")->check(sp::finite_in(0, 10000));
  app.add_option("--jitter-ms", o.jitter_ms, "Jitter, ms (uniform +-, or sigma with --jitter-normal)")->check(sp::finite_in(0, 10000));
  app.add_flag("--jitter-normal", o.jitter_normal, "Normal jitter instead of uniform");
  app.add_flag("--reorder", o.reorder, "Let packets overtake each other (default FIFO)");
  app.add_option("--loss", o.loss, "Loss rate, fraction of packets")->check(sp::finite_in(0, 0.99));
  app.add_option("--burst", o.burst, "Mean loss burst, packets (> 1: Gilbert-Elliott)")->check(sp::finite_in(1, 1e6));
  app.add_option("--rate-kbps", o.rate_kbps, "One shared channel of this capacity, kbit/s, for every packet (0: unlimited)")
      ->check(sp::finite_in(0, 1e7));
  app.add_option("--queue-kb", o.queue_kb, "The channel's tail-drop queue, kB (with --rate-kbps)")
      ->check(sp::finite_in(1.5, 1e6))->capture_default_str();
  app.add_flag("--output", o.output, "Hold packets on their way out (OUTPUT) instead of in (INPUT)");
  app.add_option("--stats", o.stats, "Write what crossed the line (totals, each second, each RTPS sender) to this JSON file");
  app.add_option("--partition", o.partition, "A:B - drop everything from A to B seconds after start");
  app.add_option("--duration", o.duration_s, "Seconds to run (default: until SIGINT/SIGTERM)")->check(sp::finite_in(0, 1e6));
  app.add_option("--probe", o.probe, "Send N UDP probes through the line first and print what it added")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--probe-port", o.probe_port, "UDP port of the probe on 127.0.0.1 (default 40000 + queue)");
  app.add_option("--seed", o.seed, "Seed of the draws")->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "Only the probe line and errors");
  if (const auto rc = sp::parse_command_line(app, argc, argv)) return *rc;
  if (!o.partition.empty()) {
    const auto c = o.partition.find(':');
    char* e1 = nullptr;
    char* e2 = nullptr;
    const double a = c == std::string::npos ? NAN : std::strtod(o.partition.substr(0, c).c_str(), &e1);
    const double b = c == std::string::npos ? NAN : std::strtod(o.partition.substr(c + 1).c_str(), &e2);
    if (!(a >= 0 && b > a) || *e1 || *e2) {
      std::fprintf(stderr, "skein-netem: --partition: expected A:B with 0 <= A < B (seconds), got '%s'\n", o.partition.c_str());
      return sp::kExitBadInput;
    }
  }
  if (o.probe > 0 && o.interface != "lo") {
    std::fprintf(stderr, "skein-netem: --probe measures on lo only (--interface lo)\n");
    return sp::kExitBadInput;
  }
  sp::set_log_name("skein-netem");
  sp::install_stop_handlers();
  return run(o);
}
