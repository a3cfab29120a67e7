#include "skein/dds/sample_history.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

namespace skein::dds {
namespace {

constexpr std::size_t kMaxRejectionsLogged = 10;
constexpr std::size_t kMaxLatencySamples = 1000000;

}  // namespace


// ---- statistics -------------------------------------------------------------------

void TopicStats::add(std::int64_t source_ns, std::int64_t now_ns) {
  ++received;
  if (latency_us.size() < kMaxLatencySamples)
    latency_us.push_back(static_cast<float>(static_cast<double>(now_ns - source_ns) * 1e-3));
}

double TopicStats::latency_percentile_us(double p) const {
  if (latency_us.empty()) return std::nan("");
  std::vector<float> v = latency_us;
  const auto i = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

// ---- inboxes ----------------------------------------------------------------------

template <class Msg>
SampleHistory<Msg>::SampleHistory(const Participant& p, const std::vector<int>& ids, ClockMode mode, std::uint64_t hash,
                  std::size_t history_steps)
    : hash_(hash), history_steps_(std::max<std::size_t>(1, history_steps)) {
  stats_.topic = Stream<Msg>::kTopics;
  for (int id : ids) {
    Topic t(p, Stream<Msg>::descriptor(), Stream<Msg>::topic(id), Stream<Msg>::qos(mode));
    Reader<typename Stream<Msg>::Wire> r(p, t, Stream<Msg>::qos(mode));
    sources_.push_back(std::unique_ptr<Source>(new Source{id, std::move(t), std::move(r), {}, 0, false, {}}));
  }
}

template <class Msg>
int SampleHistory<Msg>::poll() {
  int accepted = 0;
  for (auto& src : sources_) {
    src->reader.take([&](const typename Stream<Msg>::Wire& w, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Received<Msg> r;
      r.received_ns = wall_ns();
      std::string why = from_wire(w, &r.msg), reason = why;  // reason: a fixed phrase, for counting
      if (why.empty() && w.scenario_hash != hash_) {
        why = "scenario hash " + hash_text(w.scenario_hash) + ", expected " + hash_text(hash_);
        reason = "another scenario";
      }
      if (why.empty() && Stream<Msg>::id(w) != src->id) why = reason = "id differs from the topic's";
      if (why.empty() && plausibility_) why = reason = plausibility_->check(r.msg, now_step_);
      if (why.empty() && owner_ && !bound(*src, info.publication_handle, Stream<Msg>::author(w))) {
        why = "its writer is not the process of vehicle " + std::to_string(Stream<Msg>::author(w));
        reason = "forged writer";
      }
      if (!why.empty()) {
        ++stats_.rejected;
        ++stats_.rejected_by_reason[reason];
        if (rejections_.size() < kMaxRejectionsLogged)
          rejections_.push_back(src->reader.topic() + ": rejected sample: " + why);
        return;
      }
      if (src->any && w.sequence_no > src->last_seq + 1) stats_.lost += w.sequence_no - src->last_seq - 1;
      if (!src->any || w.sequence_no > src->last_seq) src->last_seq = w.sequence_no;
      src->any = true;
      stats_.add(w.source_time_ns, r.received_ns);
      r.source_ns = w.source_time_ns;
      const std::int64_t step = Stream<Msg>::step(r.msg);
      src->history[step] = std::move(r);
      ++accepted;
    });
    while (src->history.size() > history_steps_) src->history.erase(src->history.begin());
  }
  return accepted;
}

template <class Msg>
bool SampleHistory<Msg>::bound(Source& src, dds_instance_handle_t publication, int author) {
  dds_guid_t writer{};
  const auto it = std::find_if(src.writers.begin(), src.writers.end(), [&](const auto& w) { return w.first == publication; });
  if (it != src.writers.end()) {
    writer = it->second;
  } else {
    writer = writer_participant(src.reader.get(), publication);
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
const Received<Msg>* SampleHistory<Msg>::at(int id, std::int64_t step) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.find(step);
  return it == src->history.end() ? nullptr : &it->second;
}

template <class Msg>
const Received<Msg>* SampleHistory<Msg>::at_or_before(int id, std::int64_t step) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.upper_bound(step);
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
    const auto it = src->history.upper_bound(step);
    if (it != src->history.begin()) src->history.erase(src->history.begin(), std::prev(it));
  }
}

template <class Msg>
bool SampleHistory<Msg>::all_matched() const {
  return std::all_of(sources_.begin(), sources_.end(), [](const auto& s) { return s->reader.matched() > 0; });
}

template <class Msg>
void SampleHistory<Msg>::attach(WaitSet& ws) const {
  for (const auto& s : sources_) ws.attach(s->reader.get());
}

template class SampleHistory<agent::VehicleStateMsg>;
template class SampleHistory<agent::FormationRefMsg>;

}  // namespace skein::dds
