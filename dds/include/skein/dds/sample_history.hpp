// The receiving side of the per-vehicle sample streams: a SampleHistory subscribes to one
// topic per vehicle id and keeps, per id, the samples by step, with reception statistics.
// Every sample is checked on the way in (from_wire: malformed or non-finite; scenario hash;
// id against the topic's) and a rejected one is counted and never stored.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "skein.h"
#include "skein/control/formation_reference.hpp"
#include "skein/link/messages.hpp"
#include "skein/mission/plausibility.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"

namespace skein::dds {

/// Receive statistics of one topic (or one writer's stream).
struct TopicStats {
  std::string topic;
  std::int64_t received = 0;   // valid samples accepted
  std::int64_t rejected = 0;   // malformed, non-finite, from another scenario or implausible: never used
  std::map<std::string, std::int64_t> rejected_by_reason;
  std::int64_t lost = 0;       // sequence numbers skipped
  std::vector<float> latency_us;  // publication (source clock) to the take, first 1e6
  std::vector<float> arrival_us;  // publication to arrival in the reader, first 1e6 (time_arrivals)
  void add(std::int64_t source_ns, std::int64_t now_ns);
  double latency_percentile_us(double p) const { return percentile(latency_us, p); }
  double arrival_percentile_us(double p) const { return percentile(arrival_us, p); }
  static double percentile(std::vector<float> v, double p);  // NaN when empty
};

struct ArrivalLog;  // sample_history.cpp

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
struct Stream<skein::VehicleStateMsg> {
  using Wire = skein_msg_VehicleState;  // or CompactVehicleState, of the same fields (compact_states())
  static const dds_topic_descriptor_t* descriptor() { return state_type(); }
  static std::string topic(int id) { return state_topic(id); }
  static std::string topics() { return state_topics(); }
  static Qos qos(ClockMode m) { return state_qos(m); }
  template <class W>
  static std::int32_t id(const W& w) { return w.vehicle_id; }
  template <class W>
  static std::int32_t author(const W& w) { return w.vehicle_id; }  // whose process writes it
  static std::int64_t step(const skein::VehicleStateMsg& m) { return m.step; }
  static int author(const skein::VehicleStateMsg& m) { return m.vehicle_id; }
};
template <>
struct Stream<skein::FormationRefMsg> {
  using Wire = skein_msg_FormationReference;
  static const dds_topic_descriptor_t* descriptor() { return ref_type(); }
  static std::string topic(int id) { return ref_topic(id); }
  static std::string topics() { return ref_topics(); }
  static Qos qos(ClockMode m) { return ref_qos(m); }
  static std::int32_t id(const Wire& w) { return w.follower_id; }
  static std::int32_t author(const Wire& w) { return w.leader_id; }
  static std::int64_t step(const skein::FormationRefMsg& m) { return m.issue_step; }  // issue step
  static int author(const skein::FormationRefMsg& m) { return m.leader_id; }
};

/// Subscribes to one topic per vehicle id (skein_state_<id> or skein_ref_<id>) and keeps a
/// history of what arrived by step and author (two leaders may publish references of one
/// step to a follower while a partition lasts; a state has one author, its vehicle). Samples that fail from_wire(), carry another scenario
/// hash or an id other than their topic's are rejected, counted and never stored.
template <class Msg>
class SampleHistory {
 public:
  /// per_id false: no per-id topic is read (the samples come from take_trajectories).
  SampleHistory(const Participant& p, const std::vector<int>& ids, ClockMode mode, std::uint64_t hash,
                std::size_t history_steps, bool per_id = true);
  /// Takes what has arrived; returns the number of accepted samples.
  int poll();
  /// From now on, samples are also checked against p (plausibility.hpp), a sample's step
  /// against the receiver's step now_step (the wall clock's in real time; in lockstep pass
  /// kNoStepBound: a peer that does not wait for this process may run ahead).
  void check_plausible(const skein::Plausibility* p) { plausibility_ = p; }
  void set_now_step(std::int64_t now_step) { now_step_ = now_step; }
  /// From now on, references and trajectories are read as knots (the scenario's
  /// controller.reference_knot_steps and control period; convert.hpp) and expanded.
  void read_knots(const Knots& knots) { knots_ = knots; }
  /// Also (or only, with per_id false: no per-id topics are read) make this history's
  /// samples from the leaders' trajectories on skein_traj (controller.reference_mode:
  /// trajectory): each becomes, through maker, the reference of each id this history is
  /// for, and is then checked like a received one. References histories only.
  void take_trajectories(const Participant& p, ClockMode mode, skein::ReferenceMaker maker);
  /// Also (or only, with per_id false) take this history's states from the relays' batches
  /// on skein_states (skein-relay): each state of a batch for an id this history is for is
  /// checked like one received on its own topic, except that its writer is the relay's
  /// participant, not its vehicle's: bind_writers does not apply to it. States histories only.
  void take_batches(const Participant& p, ClockMode mode);
  /// From now on, a sample is taken only from the DDS participant owner(author) names: a
  /// state from the process that owns its vehicle id, a reference from its leader's
  /// (Rendezvous::owner). Writers are resolved once per publication handle.
  void bind_writers(std::function<dds_guid_t(int)> owner) { owner_ = std::move(owner); }
  /// From now on, also time each sample's arrival: a data-available listener, run by
  /// Cyclone's receive thread the moment a sample is in this process's reader, records
  /// publication to arrival (what ddsperf measures in its default listener mode), before
  /// any check (stats().arrival_us). The take's latency (stats().latency_us) adds this
  /// process's wake-up and take: ddsperf's waitset mode. Per-id topics only.
  void time_arrivals();
  /// A sample accepted, as it came off the wire.
  struct Tapped {
    int id;                // the topic's vehicle id; a trajectory's leader
    std::int64_t step;     // its step (a reference's or trajectory's issue step)
    std::int64_t source_ns;
    std::string_view cdr;  // its serialized form (cdr.hpp), valid during the call
    bool trajectory;       // a leader's trajectory (take_trajectories), not a per-id sample
  };
  /// From now on, samples are taken in serialized form (Reader::take_cdr) and each accepted
  /// one is handed to tap with its bytes (the monitor's flight.mcap); rejected ones are not.
  void tap(std::function<void(const Tapped&)> tap) { tap_ = std::move(tap); }
  static constexpr std::int64_t kNoStepBound = INT64_MAX / 4;
  const Received<Msg>* at(int id, std::int64_t step) const;  // any author's
  const Received<Msg>* at(int id, std::int64_t step, int author) const;
  /// The sample of step, or the newest before it (nullptr: none).
  const Received<Msg>* at_or_before(int id, std::int64_t step) const;
  const Received<Msg>* latest(int id) const;
  /// The newest sample of `author` (-1: any) whose step satisfies keep(step) (nullptr: none).
  template <class Pred>
  const Received<Msg>* newest_where(int id, Pred keep, int author = -1) const {
    const Source* src = find(id);
    if (!src) return nullptr;
    for (auto it = src->history.rbegin(); it != src->history.rend(); ++it)
      if ((author < 0 || it->first.second == author) && keep(it->first.first)) return &it->second;
    return nullptr;
  }
  /// Forgets what is older than the newest sample at or before step (that one stays: it
  /// is what at_or_before(step) answers until something newer comes).
  void drop_before(std::int64_t step);
  bool all_matched() const;
  void attach(WaitSet& ws) const;
  TopicStats stats() const;
  /// stats().received and .lost, without copying the rest.
  std::int64_t received() const { return stats_.received; }
  std::int64_t lost() const { return stats_.lost; }
  const std::vector<std::string>& rejections() const { return rejections_; }

 private:
  struct Source {
    int id;
    std::optional<Topic> topic;  // none when made from trajectories only
    std::optional<Reader<typename Stream<Msg>::Wire>> reader;
    std::map<std::pair<std::int64_t, int>, Received<Msg>> history;  // by (step, author)
    std::uint32_t last_seq = 0;
    bool any = false;
    std::vector<std::pair<dds_instance_handle_t, dds_guid_t>> writers;  // publication -> participant
  };
  bool bound(Source& src, dds_instance_handle_t publication, int author);
  /// What the wire said beside the message, for admit().
  struct Facts {
    std::uint64_t hash;
    bool relayed;  // from a relay's batch: its writer is not its author's
    bool own;  // the id is the topic's
    int author;
    std::uint32_t sequence;
    std::int64_t source_ns;
    dds_instance_handle_t publication;
    const std::string* topic;
  };
  /// The checks after decoding; stores r when they pass. Returns whether it did.
  bool admit(Source& src, Received<Msg>&& r, std::string why, const Facts& f);
  struct Trajectories {
    Topic topic;
    Reader<skein_msg_LeaderTrajectory> reader;
    skein::ReferenceMaker maker;
    skein::LeaderTrajectoryMsg scratch;
  };
  std::unique_ptr<Trajectories> trajectories_;
  struct Batches {
    Topic topic;
    Reader<skein_msg_StateBatch> reader;
  };
  std::unique_ptr<Batches> batches_;
  std::function<void(const Tapped&)> tap_;
  /// reader.take, or take_cdr while tapped, of samples of C type W: f(wire sample, info,
  /// bytes or empty).
  template <class W, class Reader, class F>
  void take(Reader& reader, F&& f);
  const Source* find(int id) const;
  Source* find_mutable(int id);
  std::uint64_t hash_;
  std::size_t history_steps_;
  const skein::Plausibility* plausibility_ = nullptr;
  std::function<dds_guid_t(int)> owner_;
  std::int64_t now_step_ = kNoStepBound;
  Knots knots_;
  /// from_wire with this history's knots (states have none).
  std::string from_wire_as(const skein_msg_VehicleState& w, skein::VehicleStateMsg* m) const { return from_wire(w, m); }
  std::string from_wire_as(const skein_msg_CompactVehicleState& w, skein::VehicleStateMsg* m) const {
    return from_wire(w, m);
  }
  std::string from_wire_as(const skein_msg_FormationReference& w, skein::FormationRefMsg* m) const {
    return from_wire(w, m, knots_);
  }
  std::shared_ptr<ArrivalLog> arrivals_;  // before sources_: it outlives the readers' listeners
  std::vector<std::unique_ptr<Source>> sources_;
  TopicStats stats_;
  std::vector<std::string> rejections_;  // the first few, for the log
};

using StateHistory = SampleHistory<skein::VehicleStateMsg>;
using RefHistory = SampleHistory<skein::FormationRefMsg>;

}  // namespace skein::dds
