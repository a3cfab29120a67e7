// The bus between vehicles: the only channel by which one vehicle hears of another.
// Rule of the lockstep (docs/architecture.md): at control step k every vehicle reads the
// samples of step k-1 and publishes those of step k, so all vehicles may step in parallel,
// and every transport (memory, DDS) produces the same trajectories.
#pragma once

#include <deque>

#include "skein/link/network.hpp"

#include <map>
#include <vector>

#include "skein/link/messages.hpp"

namespace skein {

class Bus {
 public:
  virtual ~Bus() = default;
  virtual void publish(const VehicleStateMsg& msg) = 0;
  virtual void publish(const FormationRefMsg& msg) = 0;
};

/// Deterministic in-memory bus: samples published during a step become visible to all at
/// commit(), so the order in which vehicles step does not matter. With an active Network
/// (network.hpp) each receiver reads, per sender, the newest sample the network has
/// delivered to it by the current step, out of the last keep_steps the bus retains.
/// References are kept per follower and author: a follower reads the one of the leader
/// of its own view, on that leader's link, as skein-agent does (two leaders may publish
/// to it while a partition lasts).
class InMemoryBus final : public Bus {
 public:
  InMemoryBus() = default;
  InMemoryBus(Network* network, std::int64_t keep_steps) : net_(network), keep_(keep_steps) {}
  void publish(const VehicleStateMsg& msg) override { pending_states_[msg.vehicle_id] = msg; }
  void publish(const FormationRefMsg& msg) override { pending_refs_[{msg.follower_id, msg.leader_id}] = msg; }
  void commit();
  /// A lost vehicle: its state is no longer delivered. References it issued stay with
  /// their followers (what a follower has received, it keeps).
  void remove(int id);
  /// The committed samples vehicle `id` may read (everything but its own state); its
  /// reference from `leader`, the leader of its view (-1: from whoever issued the newest).
  Inbox inbox_for(int id, int leader = -1) const;
  /// The committed state samples, ordered by vehicle id.
  std::vector<VehicleStateMsg> states() const;

 private:
  std::map<int, VehicleStateMsg> states_, pending_states_;
  using RefKey = std::pair<int, int>;  // follower, author
  std::map<RefKey, FormationRefMsg> refs_, pending_refs_;
  Network* net_ = nullptr;
  std::int64_t keep_ = 0;
  std::int64_t next_step_ = 0;  // the step the committed samples are read at
  std::map<int, std::deque<VehicleStateMsg>> state_history_;  // network: consecutive steps
  std::map<RefKey, std::map<std::int64_t, FormationRefMsg>> ref_history_;  // network: by issue step
  /// The author vehicle `id` reads its reference from: `leader`, or (-1) the newest's.
  int author_for(int id, int leader) const;
  bool impaired() const { return net_ && net_->active(); }
};

}  // namespace skein
