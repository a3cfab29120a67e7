// The swarm on DDS: topic names, the QoS table, the start-up rendezvous and the typed
// channels that carry agent/messages.hpp between processes. Used by skein-agent and
// skein-monitor; the controllers never see any of it (they get an agent::Inbox).
//
// Topics and QoS (docs/architecture.md has the table and the reasons):
//   skein_state_<id>  VehicleState        lockstep: reliable, keep-all   realtime: best-effort, keep-last
//   skein_ref_<id>    FormationReference  lockstep: reliable, keep-all   realtime: reliable, keep-last 1
//   skein_presence    Presence            reliable, transient-local, keep-last 1 per process
//   skein_mission     MissionCommand      reliable, transient-local, keep-last 1
// One topic per vehicle, so a process receives only what it reads: the leader reads no
// state, a follower its consensus neighbours' and its own reference, the monitor all.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <thread>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "skein.h"
#include "skein/agent/messages.hpp"
#include "skein/agent/scenario.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"

namespace skein::dds {

enum class ClockMode : std::uint8_t { Lockstep = 0, Realtime = 1 };
const char* to_string(ClockMode m);

std::string state_topic(int vehicle_id);
std::string ref_topic(int follower_id);
Qos state_qos(ClockMode m);
Qos ref_qos(ClockMode m);
Qos control_qos();  // presence and mission

/// Points CYCLONEDDS_URI at the shipped loopback configuration unless the user has set it.
/// Looks beside the executable first (the build copies it there), then in the source tree.
/// Returns the configuration in use.
std::string use_default_config();

/// Receive statistics of one topic (or one writer's stream).
struct TopicStats {
  std::string topic;
  std::int64_t received = 0;   // valid samples accepted
  std::int64_t rejected = 0;   // malformed, non-finite or from another scenario: never used
  std::int64_t lost = 0;       // sequence numbers skipped
  std::vector<float> latency_us;  // publication (source clock) to reception, first 1e6
  void add(std::int64_t source_ns, std::int64_t now_ns);
  double latency_percentile_us(double p) const;  // NaN when empty
};

struct Identity {
  bool monitor = false;
  int vehicle_id = -1;
  std::uint64_t scenario_hash = 0;
  ClockMode mode = ClockMode::Lockstep;
};

struct Mission {
  std::int64_t start_epoch_ns = 0;
  ClockMode mode = ClockMode::Lockstep;
  double speed = 1.0;
  bool stop = false;  // the leader was stopped: every process stops too
};

/// The start-up protocol. Every process announces itself (Presence, transient-local) and
/// says ready once its readers have matched their writers. The leader publishes the
/// mission (common epoch) once every vehicle, and the monitors it waits for, are ready.
/// An id claimed by an earlier process, or an earlier process flying another scenario or
/// clock, makes the later process refuse (refusal()).
class Rendezvous {
 public:
  Rendezvous(const Participant& p, const Identity& me);
  ~Rendezvous();
  void announce(bool ready);
  /// Takes presence samples; returns a refusal message when this process must not fly.
  std::string poll();
  std::set<int> ready_vehicles() const;
  std::set<int> present_vehicles() const;
  int ready_monitors() const;
  void publish_mission(const Mission& m);
  /// The mission once the leader has published it (takes new samples first).
  std::optional<Mission> mission();
  /// True once the leader has published a stop (after mission(), which takes it).
  bool stop_commanded() const { return stop_; }
  /// Warnings about other processes (printed by the caller once each).
  std::vector<std::string> take_warnings() { return std::exchange(warnings_, {}); }

 private:
  struct Peer {
    bool monitor = false;
    int vehicle_id = -1;
    std::int64_t pid = 0;
    std::string host;
    std::int64_t started_ns = 0;
    std::uint64_t hash = 0;
    ClockMode mode = ClockMode::Lockstep;
    bool ready = false;
  };
  bool compatible(const Peer& p) const { return p.hash == me_.scenario_hash && p.mode == me_.mode; }
  Identity me_;
  Topic presence_topic_, mission_topic_;
  Writer<skein_msg_Presence> presence_writer_;
  Reader<skein_msg_Presence> presence_reader_;
  Writer<skein_msg_MissionCommand> mission_writer_;
  Reader<skein_msg_MissionCommand> mission_reader_;
  skein_msg_Presence self_{};
  std::map<std::uint64_t, Peer> peers_;
  std::set<std::uint64_t> warned_;
  std::vector<std::string> warnings_;
  std::optional<Mission> mission_;
  bool stop_ = false;
};

/// One received sample with its reception facts.
template <class Msg>
struct Received {
  Msg msg;
  std::int64_t source_ns = 0;    // the writer's wall clock at publication
  std::int64_t received_ns = 0;  // ours, when taken
};

/// What differs between the two per-vehicle sample streams (states, references).
template <class Msg>
struct Stream;
template <>
struct Stream<agent::VehicleStateMsg> {
  using Wire = skein_msg_VehicleState;
  static const dds_topic_descriptor_t* descriptor() { return &skein_msg_VehicleState_desc; }
  static std::string topic(int id) { return state_topic(id); }
  static constexpr const char* kTopics = "skein_state_*";
  static Qos qos(ClockMode m) { return state_qos(m); }
  static std::int32_t id(const Wire& w) { return w.vehicle_id; }
  static std::int64_t step(const agent::VehicleStateMsg& m) { return m.step; }
};
template <>
struct Stream<agent::FormationRefMsg> {
  using Wire = skein_msg_FormationReference;
  static const dds_topic_descriptor_t* descriptor() { return &skein_msg_FormationReference_desc; }
  static std::string topic(int id) { return ref_topic(id); }
  static constexpr const char* kTopics = "skein_ref_*";
  static Qos qos(ClockMode m) { return ref_qos(m); }
  static std::int32_t id(const Wire& w) { return w.follower_id; }
  static std::int64_t step(const agent::FormationRefMsg& m) { return m.issue_step; }  // issue step
};

/// Subscribes to one topic per vehicle id (skein_state_<id> or skein_ref_<id>) and keeps a
/// per-step history of what arrived. Samples that fail from_wire(), carry another scenario
/// hash or an id other than their topic's are rejected, counted and never stored.
template <class Msg>
class Inbox {
 public:
  Inbox(const Participant& p, const std::vector<int>& ids, ClockMode mode, std::uint64_t hash,
        std::size_t history_steps);
  /// Takes what has arrived; returns the number of accepted samples.
  int poll();
  const Received<Msg>* at(int id, std::int64_t step) const;
  /// The sample of step, or the newest before it (nullptr: none).
  const Received<Msg>* at_or_before(int id, std::int64_t step) const;
  const Received<Msg>* latest(int id) const;
  /// Forgets what is older than the newest sample at or before step (that one stays: it
  /// is what at_or_before(step) answers until something newer comes).
  void drop_before(std::int64_t step);
  bool all_matched() const;
  void attach(WaitSet& ws) const;
  const TopicStats& stats() const { return stats_; }
  const std::vector<std::string>& rejections() const { return rejections_; }

 private:
  struct Source {
    int id;
    Topic topic;
    Reader<typename Stream<Msg>::Wire> reader;
    std::map<std::int64_t, Received<Msg>> history;
    std::uint32_t last_seq = 0;
    bool any = false;
  };
  const Source* find(int id) const;
  std::uint64_t hash_;
  std::size_t history_steps_;
  std::vector<std::unique_ptr<Source>> sources_;
  TopicStats stats_;
  std::vector<std::string> rejections_;  // the first few, for the log
};

using StateInbox = Inbox<agent::VehicleStateMsg>;
using RefInbox = Inbox<agent::FormationRefMsg>;

/// One vehicle's outgoing samples: its state, and (leader) one reference per follower.
class Outbox {
 public:
  Outbox(const Participant& p, const agent::Scenario& sc, int vehicle_id, ClockMode mode);
  /// Returns false if a reliable write stayed blocked beyond its limit (caller may retry).
  bool publish(const agent::VehicleStateMsg& m);
  bool publish(const agent::FormationRefMsg& m);
  /// Every writer has at least as many readers as vehicles that depend on it.
  bool all_matched() const;

 private:
  std::uint64_t hash_;
  Topic state_topic_;
  Writer<skein_msg_VehicleState> state_writer_;
  int state_readers_needed_;
  struct RefWriter {
    Topic topic;
    Writer<skein_msg_FormationReference> writer;
    std::unique_ptr<WireReference> wire;
  };
  std::map<int, std::unique_ptr<RefWriter>> refs_;
};

/// Realtime publication off the control thread: the control loop posts its step's samples
/// and never waits on the network (in the partition test a cut link stalled publication,
/// and with it the flight, for the length of the cut). A writer
/// thread publishes the posts in order; when kQueue posts are waiting, the oldest is
/// dropped and counted (superseded).
class AsyncOutbox {
 public:
  static constexpr std::size_t kQueue = 8;
  explicit AsyncOutbox(Outbox& out);
  ~AsyncOutbox() { finish(); }
  /// Publishes what is queued, then stops the writer thread.
  void finish();
  AsyncOutbox(const AsyncOutbox&) = delete;
  AsyncOutbox& operator=(const AsyncOutbox&) = delete;
  void post(const agent::VehicleStateMsg& state, const std::vector<agent::FormationRefMsg>& refs);
  std::int64_t superseded() const;
  std::int64_t dropped() const;  // writes that stayed blocked past their limit

 private:
  struct Post {
    agent::VehicleStateMsg state;
    std::vector<agent::FormationRefMsg> refs;
  };
  void loop();
  Outbox& out_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::deque<Post> queue_;
  std::int64_t superseded_ = 0, dropped_ = 0;
  std::thread thread_;
};

}  // namespace skein::dds
