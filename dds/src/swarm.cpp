#include "skein/dds/swarm.hpp"

#include "skein/dds/process.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>

namespace skein::dds {
namespace {

constexpr std::size_t kMaxRejectionsLogged = 10;
constexpr std::size_t kMaxLatencySamples = 1000000;

std::string hex(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string describe(bool monitor, int id, std::int64_t pid, const std::string& host) {
  return (monitor ? std::string("monitor") : "vehicle " + std::to_string(id)) + " (pid " +
         std::to_string(pid) + " on " + host + ")";
}

bool exists(const std::string& path) { return std::ifstream(path).good(); }

}  // namespace

const char* to_string(ClockMode m) { return m == ClockMode::Lockstep ? "lockstep" : "realtime"; }

std::string state_topic(int id) { return "skein_state_" + std::to_string(id); }
std::string ref_topic(int id) { return "skein_ref_" + std::to_string(id); }

Qos state_qos(ClockMode m) {
  Qos q;
  if (m == ClockMode::Lockstep)
    q.reliable(DDS_SECS(1)).keep_all();
  else
    q.best_effort().keep_last(16);
  return q;
}

Qos ref_qos(ClockMode m) {
  Qos q;
  if (m == ClockMode::Lockstep)
    q.reliable(DDS_SECS(1)).keep_all();
  else
    q.reliable(DDS_MSECS(100)).keep_last(1);
  return q;
}

Qos control_qos() {
  Qos q;
  q.reliable(DDS_SECS(1)).keep_last(1).transient_local();
  return q;
}

std::string use_default_config() {
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri && *uri) return uri;
  std::string path = executable_dir() + "/cyclonedds-loopback.xml";
  if (!exists(path)) path = SKEIN_DEFAULT_DDS_CONFIG;
  const std::string uri = "file://" + path;
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  return uri;
}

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

// ---- rendezvous -------------------------------------------------------------------

Rendezvous::Rendezvous(const Participant& p, const Identity& me)
    : me_(me),
      presence_topic_(p, &skein_msg_Presence_desc, "skein_presence", control_qos()),
      mission_topic_(p, &skein_msg_MissionCommand_desc, "skein_mission", control_qos()),
      presence_writer_(p, presence_topic_, control_qos()),
      presence_reader_(p, presence_topic_, control_qos()),
      mission_writer_(p, mission_topic_, control_qos()),
      mission_reader_(p, mission_topic_, control_qos()) {
  std::random_device rd;
  self_.token = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                static_cast<std::uint64_t>(wall_ns()) ^ (static_cast<std::uint64_t>(getpid()) << 20);
  self_.kind = me.monitor ? 1 : 0;
  self_.vehicle_id = me.monitor ? -1 : me.vehicle_id;
  self_.pid = static_cast<int32_t>(getpid());
  gethostname(self_.host, sizeof self_.host - 1);
  self_.started_ns = wall_ns();
  self_.scenario_hash = me.scenario_hash;
  self_.clock_mode = static_cast<uint8_t>(me.mode);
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

std::string Rendezvous::poll() {
  presence_reader_.take([&](const skein_msg_Presence& s, const dds_sample_info_t& info) {
    if (!info.valid_data) {
      if (info.instance_state != DDS_IST_ALIVE) peers_.erase(s.token);
      return;
    }
    if (s.token == self_.token) return;
    Peer& p = peers_[s.token];
    p.monitor = s.kind == 1;
    p.vehicle_id = s.vehicle_id;
    p.pid = s.pid;
    p.host = s.host;
    p.started_ns = s.started_ns;
    p.hash = s.scenario_hash;
    p.mode = static_cast<ClockMode>(s.clock_mode);
    p.ready = s.ready;
  });
  for (const auto& [token, p] : peers_) {
    const bool earlier = p.started_ns < self_.started_ns ||
                         (p.started_ns == self_.started_ns && token < self_.token);
    // Messages are only built for a conflict that refuses us or that is new.
    const auto who = [&p = p] { return describe(p.monitor, p.vehicle_id, p.pid, p.host); };
    if (!compatible(p)) {
      if (!earlier && warned_.count(token)) continue;
      const std::string what = who() + " flies scenario " + hex(p.hash) + " in " +
                               to_string(p.mode) + " mode; this process has " +
                               hex(me_.scenario_hash) + " in " + to_string(me_.mode) +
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

void Rendezvous::publish_mission(const Mission& m) {
  skein_msg_MissionCommand c{};
  c.origin_id = me_.vehicle_id;
  c.scenario_hash = me_.scenario_hash;
  c.clock_mode = static_cast<uint8_t>(m.mode);
  c.speed = m.speed;
  c.start_epoch_ns = m.start_epoch_ns;
  c.stop = m.stop;
  mission_writer_.write(c);
}

std::optional<Mission> Rendezvous::mission() {
  mission_reader_.take([&](const skein_msg_MissionCommand& c, const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (c.scenario_hash != me_.scenario_hash || c.clock_mode != static_cast<uint8_t>(me_.mode) ||
        !(std::isfinite(c.speed) && c.speed > 0.0)) {
      warnings_.push_back("ignoring a mission from vehicle " + std::to_string(c.origin_id) +
                          " for scenario " + hex(c.scenario_hash) + " in " +
                          to_string(static_cast<ClockMode>(c.clock_mode & 1)) + " mode");
      return;
    }
    if (c.stop) {
      stop_ = true;
      return;
    }
    mission_ = Mission{c.start_epoch_ns, static_cast<ClockMode>(c.clock_mode), c.speed, false};
  });
  return mission_;
}

// ---- inboxes ----------------------------------------------------------------------

template <class Msg>
Inbox<Msg>::Inbox(const Participant& p, const std::vector<int>& ids, ClockMode mode, std::uint64_t hash,
                  std::size_t history_steps)
    : hash_(hash), history_steps_(std::max<std::size_t>(1, history_steps)) {
  stats_.topic = Stream<Msg>::kTopics;
  for (int id : ids) {
    Topic t(p, Stream<Msg>::descriptor(), Stream<Msg>::topic(id), Stream<Msg>::qos(mode));
    Reader<typename Stream<Msg>::Wire> r(p, t, Stream<Msg>::qos(mode));
    sources_.push_back(std::unique_ptr<Source>(new Source{id, std::move(t), std::move(r), {}, 0, false}));
  }
}

template <class Msg>
int Inbox<Msg>::poll() {
  int accepted = 0;
  for (auto& src : sources_) {
    src->reader.take([&](const typename Stream<Msg>::Wire& w, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Received<Msg> r;
      r.received_ns = wall_ns();
      std::string why = from_wire(w, &r.msg);
      if (why.empty() && w.scenario_hash != hash_)
        why = "scenario hash " + hex(w.scenario_hash) + ", expected " + hex(hash_);
      if (why.empty() && Stream<Msg>::id(w) != src->id) why = "id differs from the topic's";
      if (!why.empty()) {
        ++stats_.rejected;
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
const typename Inbox<Msg>::Source* Inbox<Msg>::find(int id) const {
  for (const auto& src : sources_)
    if (src->id == id) return src.get();
  return nullptr;
}

template <class Msg>
const Received<Msg>* Inbox<Msg>::at(int id, std::int64_t step) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.find(step);
  return it == src->history.end() ? nullptr : &it->second;
}

template <class Msg>
const Received<Msg>* Inbox<Msg>::at_or_before(int id, std::int64_t step) const {
  const Source* src = find(id);
  if (!src) return nullptr;
  const auto it = src->history.upper_bound(step);
  return it == src->history.begin() ? nullptr : &std::prev(it)->second;
}

template <class Msg>
const Received<Msg>* Inbox<Msg>::latest(int id) const {
  const Source* src = find(id);
  return !src || src->history.empty() ? nullptr : &src->history.rbegin()->second;
}

template <class Msg>
void Inbox<Msg>::drop_before(std::int64_t step) {
  for (auto& src : sources_) {
    const auto it = src->history.upper_bound(step);
    if (it != src->history.begin()) src->history.erase(src->history.begin(), std::prev(it));
  }
}

template <class Msg>
bool Inbox<Msg>::all_matched() const {
  return std::all_of(sources_.begin(), sources_.end(), [](const auto& s) { return s->reader.matched() > 0; });
}

template <class Msg>
void Inbox<Msg>::attach(WaitSet& ws) const {
  for (const auto& s : sources_) ws.attach(s->reader.get());
}

template class Inbox<agent::VehicleStateMsg>;
template class Inbox<agent::FormationRefMsg>;

// ---- outbox -----------------------------------------------------------------------

Outbox::Outbox(const Participant& p, const agent::Scenario& sc, int id, ClockMode mode)
    : hash_(sc.hash),
      state_topic_(p, &skein_msg_VehicleState_desc, state_topic(id), state_qos(mode)),
      state_writer_(p, state_topic_, state_qos(mode)),
      state_readers_needed_(0) {
  for (const agent::VehicleSpec& v : sc.vehicles) {
    const std::vector<int> in = sc.state_inputs(v.id);
    state_readers_needed_ += std::count(in.begin(), in.end(), id) > 0 ? 1 : 0;
  }
  if (sc.spec(id).role == agent::Role::Leader)
    for (int f : sc.follower_ids()) {
      Topic t(p, &skein_msg_FormationReference_desc, ref_topic(f), ref_qos(mode));
      Writer<skein_msg_FormationReference> w(p, t, ref_qos(mode));
      refs_[f] = std::unique_ptr<RefWriter>(new RefWriter{
          std::move(t), std::move(w),
          std::make_unique<WireReference>(static_cast<std::uint32_t>(sc.controller.horizon_steps + 1))});
    }
}

bool Outbox::publish(const agent::VehicleStateMsg& m) {
  skein_msg_VehicleState w{};
  to_wire(m, WireStamp{hash_, wall_ns()}, &w);
  return state_writer_.write(w);
}

bool Outbox::publish(const agent::FormationRefMsg& m) {
  RefWriter& rw = *refs_.at(m.follower_id);
  to_wire(m, WireStamp{hash_, wall_ns()}, rw.wire->get());
  return rw.writer.write(*rw.wire->get());
}

bool Outbox::all_matched() const {
  if (state_writer_.matched() < state_readers_needed_) return false;
  return std::all_of(refs_.begin(), refs_.end(), [](const auto& r) { return r.second->writer.matched() > 0; });
}

// ---- asynchronous publication ------------------------------------------------------

AsyncOutbox::AsyncOutbox(Outbox& out) : out_(out), thread_([this] { loop(); }) {}

void AsyncOutbox::finish() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void AsyncOutbox::post(const agent::VehicleStateMsg& state, const std::vector<agent::FormationRefMsg>& refs) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (queue_.size() >= kQueue) {
      queue_.pop_front();
      ++superseded_;
    }
    queue_.push_back(Post{state, refs});
  }
  cv_.notify_one();
}

std::int64_t AsyncOutbox::superseded() const {
  std::lock_guard<std::mutex> lock(mu_);
  return superseded_;
}

std::int64_t AsyncOutbox::dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return dropped_;
}

void AsyncOutbox::loop() {
  for (;;) {
    Post p;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return !queue_.empty() || stop_; });
      if (queue_.empty()) return;  // stopping with nothing left to send
      p = std::move(queue_.front());
      queue_.pop_front();
    }
    std::int64_t failed = out_.publish(p.state) ? 0 : 1;
    for (const auto& r : p.refs) failed += out_.publish(r) ? 0 : 1;
    if (failed) {
      std::lock_guard<std::mutex> lock(mu_);
      dropped_ += failed;
    }
  }
}

}  // namespace skein::dds
