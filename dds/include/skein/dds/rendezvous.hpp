// The start-up rendezvous: who is there, who is ready, the common epoch, refusals and the
// stop command (docs/architecture.md, "Start-up").
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "skein.h"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"

namespace skein::dds {

struct Identity {
  bool monitor = false;
  int vehicle_id = -1;
  std::uint64_t scenario_hash = 0;
  ClockMode mode = ClockMode::Lockstep;
  bool commands = false;  // may publish the mission and the stop (the leader, or any heir)
  std::int64_t run_started_ns = 0;  // its skein run's start (process::run_started_ns), 0 by hand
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
/// clock, makes the later process refuse (refusal()) while it gathers; once it flies, a
/// conflicting Presence only warns: the process already flying wins (docs/security.md).
/// A mission command is bound to its writer: it is taken only from the DDS participant
/// whose Presence claims the command's origin id, and a stop only from the leader this
/// process follows (set_leader). Commands whose origin has not been heard yet wait.
class Rendezvous {
 public:
  Rendezvous(const Participant& p, const Identity& me);
  ~Rendezvous();
  void announce(bool ready);
  /// Takes presence samples; returns a refusal message when this process must not fly.
  std::string poll();
  std::set<int> ready_vehicles() const;
  std::set<int> present_vehicles() const;
  /// Vehicles that were present and have left (their process ended), none present now.
  std::set<int> departed_vehicles() const;
  int ready_monitors() const;
  /// Monitors of this scenario present now (ready or not; a monitor that left is not).
  int present_monitors() const;
  /// The processes of this scenario seen so far that started before this one (the flight
  /// it met, not the processes started with it): "vehicle 0 (pid 123 on host), ...".
  std::string describe_peers() const;
  void publish_mission(const Mission& m);
  /// The mission once the leader has published it (takes new samples first).
  std::optional<Mission> mission();
  /// True once the leader has published a stop (after mission(), which takes it).
  bool stop_commanded() const { return stop_; }
  /// The vehicle this process follows as leader: the only one whose stop it obeys.
  void set_leader(int id) { leader_ = id; }
  /// The DDS participant that owns vehicle id's samples: this process for its own id, else
  /// the process whose compatible Presence for id was heard first and is still alive (the
  /// incumbent). Zero when nobody claims id. Takes new Presence samples on a miss.
  dds_guid_t owner(int id);
  /// The one-way latency (its own clock's offset included) of the slowest peer heard: per
  /// peer the least of (arrival - source timestamp) over its Presence samples, a historical
  /// sample being only ever later than a fresh one. 0 when none is heard.
  std::int64_t slowest_peer_latency_ns() const;
  /// Mission commands refused (forged origin, or a stop not from the leader).
  std::int64_t refused_commands() const { return refused_commands_; }
  /// Warnings about other processes (printed by the caller once each).
  std::vector<std::string> take_warnings() { return std::exchange(warnings_, {}); }

 private:
  struct Peer {
    bool monitor = false;
    int vehicle_id = -1;
    std::int64_t pid = 0;
    std::string host;
    std::int64_t started_ns = 0;
    std::int64_t run_started_ns = 0;
    std::uint64_t hash = 0;
    ClockMode mode = ClockMode::Lockstep;
    bool ready = false;
    dds_guid_t participant{};  // of the Presence's writer
    std::uint64_t heard = 0;   // order of first hearing
    std::int64_t latency_ns = INT64_MAX;  // the least arrival - source timestamp
  };
  struct Command {
    skein_msg_MissionCommand c;
    dds_guid_t participant;  // of the command's writer
  };
  void take_presence();
  /// Whether the peer (of that Presence token) started before this process (poll()).
  bool before_me(const Peer& p, std::uint64_t token) const;
  const Peer* incumbent(int id) const;
  void refuse_command(const Command& c, const std::string& why);
  bool compatible(const Peer& p) const { return p.hash == me_.scenario_hash && p.mode == me_.mode; }
  Identity me_;
  Topic presence_topic_, mission_topic_;
  Writer<skein_msg_Presence> presence_writer_;
  Reader<skein_msg_Presence> presence_reader_;
  std::optional<Writer<skein_msg_MissionCommand>> mission_writer_;  // only a process that commands
  Reader<skein_msg_MissionCommand> mission_reader_;
  skein_msg_Presence self_{};
  std::map<std::uint64_t, Peer> peers_;
  std::set<int> departed_;  // vehicle ids whose process was heard and has ended
  std::uint64_t heard_ = 0;
  std::set<std::uint64_t> warned_;
  std::vector<std::string> warnings_;
  std::optional<Mission> mission_;
  bool stop_ = false;
  dds_guid_t own_participant_{};
  std::vector<Command> pending_;
  int leader_ = -1;
  std::int64_t refused_commands_ = 0;
};

}  // namespace skein::dds
