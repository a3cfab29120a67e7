// The sending side: one vehicle's writers (its state, and leading one reference per
// follower), and realtime publication off the control thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "skein.h"
#include "skein/link/messages.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"

namespace skein::dds {

/// Whether vehicle `id` holds its reference writers from before the flight: in the
/// trajectory mode every vehicle that may lead (one writer each); per follower, the
/// scenario's leader, and in lockstep every vehicle that may lead. In real time any other
/// vehicle that may lead creates a follower's writer when it first publishes to it
/// (Outbox::ref_writer): N writers in an election swarm instead of N(N - 1). Lockstep
/// makes them all up front because a follower there waits for exactly the reference the
/// network model delivers, which must not race a new writer's discovery.
bool writes_references_from_start(const skein::Scenario& sc, int id, ClockMode mode);

/// What a process's writers of one kind handed to the transport, counted at each write:
/// the samples, the datagrams that carried them (one per other process with a matched
/// reader under unicast, remote_participants; one under multicast; none without one) and
/// those datagrams' bytes on the wire (the serialized size plus kDatagramHeaderBytes,
/// link/wire_bytes.hpp, which tests/test_wire holds to Cyclone's serializer). Discovery,
/// heartbeats and retransmissions are not in it: only the line sees them (skein-netem --stats).
struct SendTally {
  std::int64_t samples = 0, datagrams = 0, bytes = 0;
  void add(std::size_t cdr_bytes, int copies);
};

/// One vehicle's outgoing samples: its state, and (leader) one reference per follower.
/// One thread publishes (the control thread, or AsyncOutbox's); sent() may be read from another.
class Outbox {
 public:
  /// relayed: the vehicles that read this state read it from a relay's batches (skein-relay),
  /// so one reader of it, the relay's, is all that all_matched() waits for. multicast: the
  /// transport delivers one datagram to every reader (for sent()).
  Outbox(const Participant& p, const skein::Scenario& sc, int vehicle_id, ClockMode mode, bool relayed = false,
         bool multicast = false);
  /// Returns false if a reliable write stayed blocked beyond its limit (caller may retry).
  /// In real time a state goes out at most every dds.state_period_steps, and at once when
  /// what the others act on changes (role, mode, term, pre-vote, slot, safety, avoidance).
  bool publish(const skein::VehicleStateMsg& m);
  bool publish(const skein::FormationRefMsg& m);
  bool publish(const skein::LeaderTrajectoryMsg& m);
  /// Leading: what this vehicle sends of the step: its trajectory once (reference_mode
  /// trajectory) or one reference per follower; in real time at most every
  /// dds.reference_period_steps, and at once when the term or who flies whose slot changes.
  /// Returns the writes that stayed blocked.
  int publish_leading(const std::vector<skein::FormationRefMsg>& refs, const skein::LeaderTrajectoryMsg* traj);
  /// Leading steps whose references the send period held back.
  std::int64_t held_back() const { return leading_period_.held_back(); }
  /// States the send period held back.
  std::int64_t states_held_back() const { return state_period_.held_back(); }
  /// From the next state on, its send period in real time (send_rate.hpp); safe to call
  /// from another thread than the publishing one.
  void set_state_period(int steps) { state_period_.set(steps); }
  bool trajectory_mode() const { return trajectories_; }
  /// Every writer has at least as many readers as vehicles that depend on it.
  bool all_matched() const;
  /// What was sent so far, by kind: "states", "references", "trajectories" (those written).
  std::map<std::string, SendTally> sent() const;

 private:
  /// Counts one sample written by w of cdr_bytes serialized.
  template <class W>
  void count(const char* kind, W& w, std::size_t cdr_bytes);
  bool multicast_;
  mutable std::mutex sent_mu_;
  std::map<std::string, SendTally> sent_;
  const Participant& participant_;
  ClockMode mode_;
  int id_;
  std::uint32_t horizon_samples_;
  int knot_steps_;  // controller.reference_knot_steps: the wire carries knots
  /// A real-time send period (1 in lockstep: every step): a sample goes out `period` steps
  /// after the last one sent, or at once when what its receivers act on (What) changed.
  template <class What>
  class SendPeriod {
   public:
    explicit SendPeriod(int period) : period_(period) {}
    bool active() const { return period_ > 1; }
    void set(int period) { period_ = period; }
    bool due(std::int64_t step, const What& what) {
      if (!active()) return true;
      if (step_ >= 0 && what == last_ && step - step_ < period_) {
        ++held_back_;
        return false;
      }
      step_ = step;
      last_ = what;
      return true;
    }
    std::int64_t held_back() const { return held_back_; }

   private:
    std::atomic<int> period_;
    std::int64_t step_ = -1;  // the last step sent
    What last_{};
    std::int64_t held_back_ = 0;
  };
  // A state's: role, mode, term, pre-vote, has_slot, slot, safety state, the avoided vehicle.
  using StateFacts = std::tuple<skein::Role, skein::Mode, std::uint32_t, bool, bool, std::int32_t, skein::SafetyState,
                                std::int32_t>;
  SendPeriod<StateFacts> state_period_;   // dds.state_period_steps, or as send_rate.hpp sets it
  bool counts_sent_;                      // a period that is or may become longer than a step:
  std::uint32_t states_sent_ = 0;         // then the wire's sequence counts what was sent
  // Leading: the term, and a fingerprint of who flies whose slot.
  SendPeriod<std::pair<std::uint32_t, std::uint64_t>> leading_period_;  // dds.reference_period_steps
  std::set<int> may_write_;  // per-follower mode: the vehicles whose references this one may write
  std::uint64_t hash_;
  Topic state_topic_;
  Writer<skein_msg_VehicleState> state_writer_;
  int state_readers_needed_;
  struct RefWriter {
    Topic topic;
    Writer<skein_msg_FormationReference> writer;
    std::unique_ptr<WireReference> wire;
    std::uint32_t sent = 0;  // with a send period: the wire's sequence counts what was sent
  };
  /// The writer of `follower`'s references, created at its first use (throws
  /// std::logic_error if `follower` is not in may_write_).
  RefWriter& ref_writer(int follower);
  std::map<int, std::unique_ptr<RefWriter>> refs_;  // per-follower mode: the followers written to so far
  struct TrajWriter {
    Topic topic;
    Writer<skein_msg_LeaderTrajectory> writer;
    WireTrajectory wire;
    std::uint32_t sent = 0;
  };
  std::unique_ptr<TrajWriter> traj_;  // reference_mode trajectory, in a vehicle that may lead
  bool trajectories_ = false;          // reference_mode trajectory
};

/// Realtime publication off the control thread: the control loop posts its step's samples
/// and never waits on the network (in the partition test a cut link stalled publication,
/// and with it the flight, for the length of the cut). A writer thread publishes the posts
/// in order; when kQueue posts are waiting, the oldest is dropped and counted (superseded).
/// Posts are recycled: the copy of a step's samples is made outside the lock into a post
/// that keeps its capacity, and the lock only moves posts between lists. An exception on
/// the writer thread stops it and is kept: error() says what, and the caller stops (exit 3).
class AsyncOutbox {
 public:
  static constexpr std::size_t kQueue = 8;
  explicit AsyncOutbox(Outbox& out);
  ~AsyncOutbox() { finish(); }
  /// Publishes what is queued, then stops the writer thread.
  void finish();
  AsyncOutbox(const AsyncOutbox&) = delete;
  AsyncOutbox& operator=(const AsyncOutbox&) = delete;
  /// The step's samples: the state and what leading sends (Outbox::publish_leading).
  void post(const skein::VehicleStateMsg& state, const std::vector<skein::FormationRefMsg>& refs,
            const skein::LeaderTrajectoryMsg* traj);
  std::int64_t superseded() const;
  std::int64_t dropped() const;  // writes that stayed blocked past their limit
  /// Empty while the writer thread is well; else what stopped it.
  std::string error() const;

 private:
  struct Post {
    skein::VehicleStateMsg state;
    std::vector<skein::FormationRefMsg> refs;
    skein::LeaderTrajectoryMsg traj;
    bool has_traj = false;
  };
  void loop();
  Post take_spare();  // under mu_
  Outbox& out_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::deque<Post> queue_;
  std::vector<Post> spare_;  // published posts, kept for their capacity
  std::int64_t superseded_ = 0, dropped_ = 0;
  std::string error_;
  std::thread thread_;
};

}  // namespace skein::dds
