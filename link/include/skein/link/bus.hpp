// The bus between vehicles: the only channel by which one vehicle hears of another.
// Rule of the lockstep (docs/architecture.md): at control step k every vehicle reads the
// samples of step k-1 and publishes those of step k, so all vehicles may step in parallel,
// and every transport (memory, DDS) produces the same trajectories.
#pragma once

#include <deque>
#include <map>
#include <vector>

#include "skein/link/messages.hpp"
#include "skein/link/neighbours.hpp"
#include "skein/link/network.hpp"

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
///
/// A receiver that says what it listens to (Interest) gets the states of the vehicles
/// within its radius of the place it gives, by the positions committed last, and of the
/// ids it names: a grid over those positions (neighbours.hpp) answers in O(neighbours).
/// Without an impaired network a receiver's inbox is a read of committed samples only, so
/// receivers may ask at the same time; with one, the network model's memo is written and
/// they must ask one at a time.
class InMemoryBus final : public Bus {
 public:
  InMemoryBus() = default;
  /// listen_radius_m: the largest radius a receiver's Interest may have (the grid's cell);
  /// infinite when every receiver hears every vehicle.
  InMemoryBus(Network* network, std::int64_t keep_steps,
              double listen_radius_m = std::numeric_limits<double>::infinity());
  void publish(const VehicleStateMsg& msg) override;
  void publish(const FormationRefMsg& msg) override;
  void commit();
  /// A lost vehicle: its state is no longer delivered. References it issued stay with
  /// their followers (what a follower has received, it keeps).
  void remove(int id);
  /// The committed samples vehicle `id` may read (everything but its own state); its
  /// reference from `leader`, the leader of its view (-1: from whoever issued the newest).
  Inbox inbox_for(int id, int leader = -1) const;
  /// The same, for what `interest` names (nullptr: every vehicle), into `in` (its storage reused).
  void inbox_for(int id, int leader, const Interest* interest, Inbox* in) const;
  /// Whether inbox_for may be called from several threads at once (no impaired network).
  bool concurrent_reads() const { return !impaired(); }
  /// The committed state samples, ordered by vehicle id.
  std::vector<VehicleStateMsg> states() const;

 private:
  std::map<int, VehicleStateMsg> states_, pending_states_;
  using RefKey = std::pair<int, int>;  // follower, author
  std::map<RefKey, FormationRefMsg> refs_, pending_refs_;
  // What was published since the last commit. The pending maps keep their entries from
  // step to step, so that a step's samples are copied into storage that already exists.
  std::vector<int> pending_state_ids_;
  std::vector<RefKey> pending_ref_keys_;
  Network* net_ = nullptr;
  std::int64_t keep_ = 0;
  std::int64_t next_step_ = 0;  // the step the committed samples are read at
  std::vector<const VehicleStateMsg*> by_id_;  // the committed states, indexed by vehicle id
  std::vector<int> grid_ids_;                  // the vehicle of each point of the grid
  NeighbourGrid grid_{1.0};
  bool listening_ = false;                     // a finite listen radius: the grid is kept
  std::map<int, std::deque<VehicleStateMsg>> state_history_;  // network: consecutive steps
  std::map<RefKey, std::map<std::int64_t, FormationRefMsg>> ref_history_;  // network: by issue step
  /// The ids a receiver's interest covers, ascending, but its own.
  void candidates(int id, const Interest& interest, std::vector<int>* out) const;
  /// The author vehicle `id` reads its reference from: `leader`, or (-1) the newest's.
  int author_for(int id, int leader) const;
  bool impaired() const { return net_ && net_->active(); }
  void index();  // by_id_ and the grid from states_
};

}  // namespace skein
