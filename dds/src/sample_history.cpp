#include "skein/dds/sample_history.hpp"

#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <stdexcept>
#include <type_traits>

#include "dds/ddsi/ddsi_serdata.h"

namespace skein::dds {

/// Arrival latencies, written by Cyclone's receive threads, read by the owner's stats().
struct ArrivalLog {
  mutable std::mutex mu;
  std::vector<float> us;
};

namespace {

constexpr std::size_t kMaxRejectionsLogged = 10;
constexpr std::size_t kMaxLatencySamples = 1000000;

/// The data-available listener of time_arrivals: reads (marking read) what is new, in
/// serialized form, so that nothing is deserialized twice (the owner's take comes later,
/// takes all and converts), and logs each valid sample's age from the writer's source
/// timestamp. Cyclone stamps it as dds_write begins, after skein's own stamp
/// (source_time_ns, from which the take is timed) and the conversion: under a µs later.
void on_arrival(dds_entity_t reader, void* arg) {
  const std::int64_t now = wall_ns();
  auto* log = static_cast<ArrivalLog*>(arg);
  constexpr int kBatch = 16;
  for (;;) {
    ddsi_serdata* samples[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_readcdr(reader, samples, kBatch, infos, DDS_NOT_READ_SAMPLE_STATE);
    if (n <= 0) return;
    {
      std::lock_guard<std::mutex> lock(log->mu);
      for (int i = 0; i < n; ++i)
        if (infos[i].valid_data && log->us.size() < kMaxLatencySamples)
          log->us.push_back(static_cast<float>(static_cast<double>(now - infos[i].source_timestamp) * 1e-3));
    }
    for (int i = 0; i < n; ++i)
      if (samples[i]) ddsi_serdata_unref(samples[i]);
    if (n < kBatch) return;
  }
}

}  // namespace

// ---- statistics -------------------------------------------------------------------

void TopicStats::add(std::int64_t source_ns, std::int64_t now_ns) {
  ++received;
  if (latency_us.size() < kMaxLatencySamples)
    latency_us.push_back(static_cast<float>(static_cast<double>(now_ns - source_ns) * 1e-3));
}

double TopicStats::percentile(std::vector<float> v, double p) {
  if (v.empty()) return std::nan("");
  const auto i = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

// ---- inboxes ----------------------------------------------------------------------

template <class Msg>
SampleHistory<Msg>::SampleHistory(const Participant& p, const std::vector<int>& ids, ClockMode mode, std::uint64_t hash,
                                  std::size_t history_steps, bool per_id)
    : hash_(hash), history_steps_(std::max<std::size_t>(1, history_steps)) {
  stats_.topic = Stream<Msg>::topics();
  for (int id : ids) {
    auto src = std::make_unique<Source>();
    src->id = id;
    if (per_id) {
      src->topic.emplace(p, Stream<Msg>::descriptor(), Stream<Msg>::topic(id), Stream<Msg>::qos(mode));
      src->reader.emplace(p, *src->topic, Stream<Msg>::qos(mode));
    }
    sources_.push_back(std::move(src));
  }
}

template <class Msg>
void SampleHistory<Msg>::take_trajectories(const Participant& p, ClockMode mode, skein::ReferenceMaker maker) {
  if constexpr (std::is_same_v<Msg, skein::FormationRefMsg>) {
    Topic t(p, trajectory_type(), trajectory_topic(), ref_qos(mode));
    Reader<skein_msg_LeaderTrajectory> r(p, t, ref_qos(mode));
    trajectories_.reset(new Trajectories{std::move(t), std::move(r), std::move(maker), {}});
    if (sources_.empty() || !sources_.front()->reader) stats_.topic = trajectory_topic();
  } else {
    throw std::logic_error("take_trajectories: only references are made from trajectories");
  }
}

template <class Msg>
void SampleHistory<Msg>::take_batches(const Participant& p, ClockMode mode) {
  if constexpr (std::is_same_v<Msg, skein::VehicleStateMsg>) {
    Topic t(p, batch_type(), batch_topic(), state_qos(mode));
    Reader<skein_msg_StateBatch> r(p, t, state_qos(mode));
    batches_.reset(new Batches{std::move(t), std::move(r)});
    if (sources_.empty() || !sources_.front()->reader) stats_.topic = batch_topic();
  } else {
    throw std::logic_error("take_batches: only states come in batches");
  }
}

template <class Msg>
bool SampleHistory<Msg>::admit(Source& src, Received<Msg>&& r, std::string why, const Facts& f) {
  std::string reason = why;  // a fixed phrase, for counting
  if (why.empty() && f.hash != hash_) {
    why = "scenario hash " + hash_text(f.hash) + ", expected " + hash_text(hash_);
    reason = "another scenario";
  }
  if (why.empty() && !f.own) why = reason = "id differs from the topic's";
  if (why.empty() && plausibility_) why = reason = plausibility_->check(r.msg, now_step_);
  if (why.empty() && owner_ && !f.relayed && !bound(src, f.publication, f.author)) {
    why = "its writer is not the process of vehicle " + std::to_string(f.author);
    reason = "forged writer";
  }
  if (!why.empty()) {
    ++stats_.rejected;
    ++stats_.rejected_by_reason[reason];
    if (rejections_.size() < kMaxRejectionsLogged) rejections_.push_back(*f.topic + ": rejected sample: " + why);
    return false;
  }
  if (src.any && f.sequence > src.last_seq + 1) stats_.lost += f.sequence - src.last_seq - 1;
  if (!src.any || f.sequence > src.last_seq) src.last_seq = f.sequence;
  src.any = true;
  stats_.add(f.source_ns, r.received_ns);
  r.source_ns = f.source_ns;
  const std::pair<std::int64_t, int> key{Stream<Msg>::step(r.msg), Stream<Msg>::author(r.msg)};
  src.history[key] = std::move(r);
  return true;
}

template <class Msg>
template <class W, class Reader, class F>
void SampleHistory<Msg>::take(Reader& reader, F&& f) {
  if (tap_)
    reader.template take_cdr<W>(f);
  else
    reader.template take<W>([&](const W& w, const dds_sample_info_t& info) { f(w, info, std::string_view()); });
}

template <class Msg>
int SampleHistory<Msg>::poll() {
  int accepted = 0;
  for (auto& src : sources_) {
    if (!src->reader) continue;
    const auto one = [&](const auto& w, const dds_sample_info_t& info, std::string_view cdr) {
      if (!info.valid_data) return;
      Received<Msg> r;
      r.received_ns = wall_ns();
      std::string why = from_wire_as(w, &r.msg);
      const std::int64_t step = Stream<Msg>::step(r.msg);
      if (admit(*src, std::move(r), std::move(why),
                Facts{w.scenario_hash, false, Stream<Msg>::id(w) == src->id, Stream<Msg>::author(w), w.sequence_no,
                      w.source_time_ns, info.publication_handle, &src->reader->topic()})) {
        ++accepted;
        if (tap_) tap_(Tapped{src->id, step, w.source_time_ns, cdr, false});
      }
    };
    if constexpr (std::is_same_v<Msg, skein::VehicleStateMsg>)
      if (compact_states()) {
        take<skein_msg_CompactVehicleState>(*src->reader, one);
        continue;
      }
    take<typename Stream<Msg>::Wire>(*src->reader, one);
  }
  if constexpr (std::is_same_v<Msg, skein::FormationRefMsg>) {
    if (Trajectories* t = trajectories_.get())
      take<skein_msg_LeaderTrajectory>(t->reader, [&](const skein_msg_LeaderTrajectory& w, const dds_sample_info_t& info, std::string_view cdr) {
        if (!info.valid_data) return;
        const std::int64_t now = wall_ns();
        const std::string why = from_wire(w, &t->scratch, knots_);
        const Facts f{w.scenario_hash, false, true, w.leader_id, w.sequence_no, w.source_time_ns, info.publication_handle,
                      &t->reader.topic()};
        bool any = false;
        for (auto& src : sources_) {
          Received<Msg> r;
          r.received_ns = now;
          // A trajectory that gives this id no slot (its own, while it leads) is not for it.
          if (why.empty() && !t->maker.make(t->scratch, src->id, &r.msg)) continue;
          if (admit(*src, std::move(r), why, f)) {
            ++accepted;
            any = true;
          }
        }
        if (any && tap_) tap_(Tapped{w.leader_id, w.issue_step, w.source_time_ns, cdr, true});
      });
  }
  if constexpr (std::is_same_v<Msg, skein::VehicleStateMsg>) {
    if (Batches* b = batches_.get())
      b->reader.take([&](const skein_msg_StateBatch& batch, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        const std::int64_t now = wall_ns();
        for (std::uint32_t i = 0; i < batch.states._length; ++i) {
          const skein_msg_VehicleState& w = batch.states._buffer[i];
          Source* src = find_mutable(w.vehicle_id);
          if (!src) continue;  // a vehicle this one does not listen to
          Received<Msg> r;
          r.received_ns = now;
          std::string why = from_wire(w, &r.msg);
          if (admit(*src, std::move(r), std::move(why),
                    Facts{w.scenario_hash, true, true, w.vehicle_id, w.sequence_no, w.source_time_ns,
                          info.publication_handle, &b->reader.topic()}))
            ++accepted;
        }
      });
  }
  for (auto& src : sources_)
    while (src->history.size() > history_steps_) src->history.erase(src->history.begin());
  return accepted;
}

template <class Msg>
bool SampleHistory<Msg>::bound(Source& src, dds_instance_handle_t publication, int author) {
  dds_guid_t writer{};
  const auto it = std::find_if(src.writers.begin(), src.writers.end(), [&](const auto& w) { return w.first == publication; });
  if (it != src.writers.end()) {
    writer = it->second;
  } else {
    writer = writer_participant(src.reader ? src.reader->get() : trajectories_->reader.get(), publication);
    if (known(writer) && src.writers.size() < 64) src.writers.emplace_back(publication, writer);
  }
  const dds_guid_t owner = owner_(author);
  return known(owner) && same(writer, owner);
}

template <class Msg>
const typename SampleHistory<Msg>::Source* SampleHistory<Msg>::find(int id) const {
  for (const auto& src : sources_)
    if (src->id == id) return src.get();
  return nullptr;
}

template <class Msg>
typename SampleHistory<Msg>::Source* SampleHistory<Msg>::find_mutable(int id) {
  return const_cast<Source*>(find(id));
}

template <class Msg>
const Received<Msg>* SampleHistory<Msg>::at(int id, std::int64_t step) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.lower_bound({step, INT_MIN});
  return it == src->history.end() || it->first.first != step ? nullptr : &it->second;
}

template <class Msg>
const Received<Msg>* SampleHistory<Msg>::at(int id, std::int64_t step, int author) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.find({step, author});
  return it == src->history.end() ? nullptr : &it->second;
}

template <class Msg>
const Received<Msg>* SampleHistory<Msg>::at_or_before(int id, std::int64_t step) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.upper_bound({step, INT_MAX});
  return it == src->history.begin() ? nullptr : &std::prev(it)->second;
}

template <class Msg>
const Received<Msg>* SampleHistory<Msg>::latest(int id) const {
  const Source* src = find(id);
  return !src || src->history.empty() ? nullptr : &src->history.rbegin()->second;
}

template <class Msg>
void SampleHistory<Msg>::drop_before(std::int64_t step) {
  for (auto& src : sources_) {
    const auto it = src->history.upper_bound({step, INT_MAX});
    if (it != src->history.begin()) src->history.erase(src->history.begin(), std::prev(it));
  }
}

template <class Msg>
bool SampleHistory<Msg>::all_matched() const {
  if (trajectories_ && trajectories_->reader.matched() == 0) return false;
  if (batches_ && batches_->reader.matched() == 0) return false;
  return std::all_of(sources_.begin(), sources_.end(), [](const auto& s) { return !s->reader || s->reader->matched() > 0; });
}

template <class Msg>
void SampleHistory<Msg>::time_arrivals() {
  if (arrivals_) return;
  arrivals_ = std::make_shared<ArrivalLog>();
  dds_listener_t* l = dds_create_listener(arrivals_.get());
  dds_lset_data_available(l, on_arrival);
  for (const auto& s : sources_)
    if (s->reader) check(dds_set_listener(s->reader->get(), l), "dds_set_listener");
  dds_delete_listener(l);
}

template <class Msg>
TopicStats SampleHistory<Msg>::stats() const {
  TopicStats s = stats_;
  if (arrivals_) {
    std::lock_guard<std::mutex> lock(arrivals_->mu);
    s.arrival_us = arrivals_->us;
  }
  return s;
}

template <class Msg>
void SampleHistory<Msg>::attach(WaitSet& ws) const {
  for (const auto& s : sources_)
    if (s->reader) ws.attach(s->reader->get());
  if (trajectories_) ws.attach(trajectories_->reader.get());
  if (batches_) ws.attach(batches_->reader.get());
}

template class SampleHistory<skein::VehicleStateMsg>;
template class SampleHistory<skein::FormationRefMsg>;

}  // namespace skein::dds
