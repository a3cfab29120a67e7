#include "skein/dds/rendezvous.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <tuple>

namespace skein::dds {
namespace {

std::string describe(bool monitor, int id, std::int64_t pid, const std::string& host) {
  return (monitor ? std::string("monitor") : "vehicle " + std::to_string(id)) + " (pid " +
         std::to_string(pid) + " on " + host + ")";
}

}  // namespace


// ---- rendezvous -------------------------------------------------------------------

Rendezvous::Rendezvous(const Participant& p, const Identity& me)
    : me_(me),
      presence_topic_(p, presence_type(), presence_topic(), control_qos()),
      mission_topic_(p, mission_type(), mission_topic(), control_qos()),
      presence_writer_(p, presence_topic_, control_qos()),
      presence_reader_(p, presence_topic_, control_qos()),
      mission_reader_(p, mission_topic_, control_qos()) {
  std::random_device rd;
  self_.token = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                static_cast<std::uint64_t>(wall_ns()) ^ (static_cast<std::uint64_t>(getpid()) << 20);
  self_.kind = me.monitor ? 1 : 0;
  self_.vehicle_id = me.monitor ? -1 : me.vehicle_id;
  self_.pid = static_cast<int32_t>(getpid());
  gethostname(self_.host, sizeof self_.host - 1);
  self_.started_ns = wall_ns();
  self_.run_started_ns = me.run_started_ns;
  self_.scenario_hash = me.scenario_hash;
  self_.clock_mode = static_cast<uint8_t>(me.mode);
  dds_get_guid(p.get(), &own_participant_);
  if (me.commands) mission_writer_.emplace(p, mission_topic_, control_qos());
}

Rendezvous::~Rendezvous() {
  try {
    presence_writer_.unregister(self_);
  } catch (...) {
  }
}

void Rendezvous::announce(bool ready) {
  self_.ready = ready;
  presence_writer_.write(self_);
}

void Rendezvous::take_presence() {
  presence_reader_.take([&](const skein_msg_Presence& s, const dds_sample_info_t& info) {
    if (!info.valid_data) {
      if (info.instance_state != DDS_IST_ALIVE) {
        const auto it = peers_.find(s.token);
        if (it != peers_.end() && !it->second.monitor && compatible(it->second)) departed_.insert(it->second.vehicle_id);
        peers_.erase(s.token);
      }
      return;
    }
    if (s.token == self_.token) return;
    Peer& p = peers_[s.token];
    p.monitor = s.kind == 1;
    p.vehicle_id = s.vehicle_id;
    p.pid = s.pid;
    p.host = s.host;
    p.started_ns = s.started_ns;
    p.run_started_ns = s.run_started_ns;
    p.hash = s.scenario_hash;
    p.mode = static_cast<ClockMode>(s.clock_mode);
    p.ready = s.ready;
    p.participant = writer_participant(presence_reader_.get(), info.publication_handle);
    if (p.heard == 0) p.heard = ++heard_;
    p.latency_ns = std::min(p.latency_ns, wall_ns() - info.source_timestamp);
  });
}

std::int64_t Rendezvous::slowest_peer_latency_ns() const {
  std::int64_t slowest = 0;
  for (const auto& [token, p] : peers_)
    if (compatible(p) && p.latency_ns != INT64_MAX) slowest = std::max(slowest, p.latency_ns);
  return slowest;
}

const Rendezvous::Peer* Rendezvous::incumbent(int id) const {
  const Peer* best = nullptr;
  for (const auto& [token, p] : peers_)
    if (!p.monitor && p.vehicle_id == id && compatible(p) && known(p.participant) && (!best || p.heard < best->heard))
      best = &p;
  return best;
}

dds_guid_t Rendezvous::owner(int id) {
  if (!me_.monitor && id == me_.vehicle_id) return own_participant_;
  const Peer* p = incumbent(id);
  if (!p) {
    take_presence();
    p = incumbent(id);
  }
  return p ? p->participant : dds_guid_t{};
}

bool Rendezvous::before_me(const Peer& p, std::uint64_t token) const {
  // By its run's start, then its own, then the token: every process of a run started first
  // is earlier than every process of one started after it, so of two runs started at once
  // on one domain, one flies whole and the other is refused whole.
  const auto key = [](std::int64_t run, std::int64_t own, std::uint64_t tok) {
    return std::tuple(run ? run : own, own, tok);
  };
  return key(p.run_started_ns, p.started_ns, token) < key(self_.run_started_ns, self_.started_ns, self_.token);
}

std::string Rendezvous::poll() {
  take_presence();
  for (const auto& [token, p] : peers_) {
    bool earlier = before_me(p, token);
    // Messages are only built for a conflict that refuses us or that is new.
    const auto who = [&p = p] { return describe(p.monitor, p.vehicle_id, p.pid, p.host); };
    if (mission_) earlier = false;  // flying: the incumbent wins, a later claim only warns
    if (!compatible(p)) {
      if (!earlier && warned_.count(token)) continue;
      const std::string what = who() + " flies scenario " + hash_text(p.hash) + " in " +
                               to_string(p.mode) + " mode; this process has " +
                               hash_text(me_.scenario_hash) + " in " + to_string(me_.mode) +
                               " mode (every process of a swarm loads the same scenario file "
                               "and clock mode)";
      if (earlier) return "refused: " + what;
      warned_.insert(token);
      warnings_.push_back("ignoring " + what);
    } else if (!me_.monitor && !p.monitor && p.vehicle_id == me_.vehicle_id) {
      if (earlier)
        return "refused: vehicle id " + std::to_string(me_.vehicle_id) + " is already claimed by " + who();
      if (warned_.insert(token).second)
        warnings_.push_back("a later process, " + who() + ", also claims this id; it will refuse");
    }
  }
  return {};
}

std::set<int> Rendezvous::present_vehicles() const {
  std::set<int> out;
  if (!me_.monitor) out.insert(me_.vehicle_id);
  for (const auto& [t, p] : peers_)
    if (!p.monitor && compatible(p)) out.insert(p.vehicle_id);
  return out;
}

std::set<int> Rendezvous::departed_vehicles() const {
  std::set<int> out;
  const std::set<int> present = present_vehicles();
  for (int id : departed_)
    if (!present.count(id)) out.insert(id);
  return out;
}

std::string Rendezvous::describe_peers() const {
  std::string out;
  for (const auto& [t, p] : peers_) {
    if (!compatible(p) || !before_me(p, t)) continue;  // a later one is not the flight under way
    out += out.empty() ? "" : ", ";
    out += describe(p.monitor, p.vehicle_id, p.pid, p.host);
  }
  return out.empty() ? "no process seen yet" : out;
}

std::set<int> Rendezvous::ready_vehicles() const {
  std::set<int> out;
  if (!me_.monitor && self_.ready) out.insert(me_.vehicle_id);
  for (const auto& [t, p] : peers_)
    if (!p.monitor && p.ready && compatible(p)) out.insert(p.vehicle_id);
  return out;
}

int Rendezvous::ready_monitors() const {
  int n = me_.monitor && self_.ready ? 1 : 0;
  for (const auto& [t, p] : peers_) n += p.monitor && p.ready && compatible(p) ? 1 : 0;
  return n;
}

int Rendezvous::present_monitors() const {
  int n = 0;
  for (const auto& [t, p] : peers_) n += p.monitor && compatible(p) ? 1 : 0;
  return n;
}

void Rendezvous::publish_mission(const Mission& m) {
  skein_msg_MissionCommand c{};
  c.origin_id = me_.vehicle_id;
  c.scenario_hash = me_.scenario_hash;
  c.clock_mode = static_cast<uint8_t>(m.mode);
  c.speed = m.speed;
  c.start_epoch_ns = m.start_epoch_ns;
  c.stop = m.stop;
  if (!mission_writer_) throw std::logic_error("publish_mission: this process does not command the swarm");
  mission_writer_->write(c);
  if (m.stop) {
    // A stop is obeyed only from a writer the receivers can still trace to this process
    // (mission()): stay until every reader has it, and a little longer, so that each takes
    // it while this participant is still matched (they poll about five times a second).
    dds_wait_for_acks(mission_writer_->get(), DDS_MSECS(300));
    usleep(300000);
  }
}

void Rendezvous::refuse_command(const Command& c, const std::string& why) {
  ++refused_commands_;
  if (refused_commands_ <= 5)  // logged with a limit: a flood of forgeries is counted, not printed
    warnings_.push_back("refused a " + std::string(c.c.stop ? "stop" : "mission") + " command claiming vehicle " +
                        std::to_string(c.c.origin_id) + ": " + why);
}

std::optional<Mission> Rendezvous::mission() {
  mission_reader_.take([&](const skein_msg_MissionCommand& c, const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (c.scenario_hash != me_.scenario_hash || c.clock_mode != static_cast<uint8_t>(me_.mode) ||
        !(std::isfinite(c.speed) && c.speed > 0.0)) {
      warnings_.push_back("ignoring a mission from vehicle " + std::to_string(c.origin_id) +
                          " for scenario " + hash_text(c.scenario_hash) + " in " +
                          to_string(static_cast<ClockMode>(c.clock_mode & 1)) + " mode");
      return;
    }
    pending_.push_back(Command{c, writer_participant(mission_reader_.get(), info.publication_handle)});
  });
  // Each command is bound to the writer of its origin's Presence; one whose origin is not
  // heard yet waits (the two topics need not arrive in order), a bounded number of them.
  std::vector<Command> waiting;
  for (const Command& cmd : pending_) {
    const int origin = cmd.c.origin_id;
    bool bound = !me_.monitor && origin == me_.vehicle_id && same(cmd.participant, own_participant_);
    bool heard = bound;
    for (const auto& [token, p] : peers_)
      if (!p.monitor && p.vehicle_id == origin && compatible(p) && known(p.participant)) {
        heard = true;
        bound = bound || same(p.participant, cmd.participant);
      }
    if (!heard) {
      if (waiting.size() < 64) waiting.push_back(cmd);
      continue;
    }
    if (!bound) {
      refuse_command(cmd, "its writer is not that vehicle's process (a forged origin)");
      continue;
    }
    if (cmd.c.stop) {
      if (leader_ >= 0 && origin != leader_) {
        refuse_command(cmd, "only the leader this process follows (vehicle " + std::to_string(leader_) +
                                ") may stop the swarm");
        continue;
      }
      stop_ = true;
      continue;
    }
    mission_ = Mission{cmd.c.start_epoch_ns, static_cast<ClockMode>(cmd.c.clock_mode), cmd.c.speed, false};
  }
  pending_ = std::move(waiting);
  return mission_;
}

}  // namespace skein::dds
