// The bus between vehicles: the only channel by which one vehicle hears of another.
// Rule of the lockstep (docs/architecture.md): at control step k every vehicle reads the
// samples of step k-1 and publishes those of step k, so all vehicles may step in parallel,
// and every transport (memory, DDS) produces the same trajectories.
#pragma once

#include <deque>

#include "skein/agent/network.hpp"

#include <map>
#include <vector>

#include "skein/agent/messages.hpp"

namespace skein::agent {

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
class InMemoryBus final : public Bus {
 public:
  InMemoryBus() = default;
  InMemoryBus(Network* network, std::int64_t keep_steps) : net_(network), keep_(keep_steps) {}
  void publish(const VehicleStateMsg& msg) override { pending_states_[msg.vehicle_id] = msg; }
  void publish(const FormationRefMsg& msg) override { pending_refs_[msg.follower_id] = msg; }
  void commit();
  /// A lost vehicle: its state is no longer delivered. References it issued stay with
  /// their followers (what a follower has received, it keeps).
  void remove(int id);
  /// The committed samples vehicle `id` may read (everything but its own state).
  Inbox inbox_for(int id) const;
  /// The committed state samples, ordered by vehicle id.
  std::vector<VehicleStateMsg> states() const;

 private:
  std::map<int, VehicleStateMsg> states_, pending_states_;
  std::map<int, FormationRefMsg> refs_, pending_refs_;
  Network* net_ = nullptr;
  std::int64_t keep_ = 0;
  std::int64_t next_step_ = 0;  // the step the committed samples are read at
  std::map<int, std::deque<VehicleStateMsg>> state_history_;  // network: consecutive steps
  std::map<int, std::deque<FormationRefMsg>> ref_history_;
  bool impaired() const { return net_ && net_->active(); }
};

}  // namespace skein::agent
