#include "skein/dds/outbox.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "skein/link/wire_bytes.hpp"

namespace skein::dds {

void SendTally::add(std::size_t cdr_bytes, int copies) {
  ++samples;
  datagrams += copies;
  bytes += static_cast<std::int64_t>(copies) * static_cast<std::int64_t>(cdr_bytes + kDatagramHeaderBytes);
}

// ---- outbox -----------------------------------------------------------------------

bool writes_references_from_start(const skein::Scenario& sc, int id, ClockMode mode) {
  if (!sc.may_lead(id)) return false;
  return sc.controller.trajectory_references || sc.spec(id).role == skein::Role::Leader ||
         mode == ClockMode::Lockstep;
}

Outbox::Outbox(const Participant& p, const skein::Scenario& sc, int id, ClockMode mode, bool relayed, bool multicast)
    : multicast_(multicast),
      participant_(p),
      mode_(mode),
      id_(id),
      horizon_samples_(static_cast<std::uint32_t>(sc.controller.horizon_steps + 1)),
      knot_steps_(sc.controller.reference_knot_steps),
      state_period_(mode == ClockMode::Realtime ? sc.state_period_steps : 1),
      counts_sent_(mode == ClockMode::Realtime &&
                   (sc.state_period_steps > 1 || sc.max_state_period_steps > sc.state_period_steps)),
      leading_period_(mode == ClockMode::Realtime ? sc.reference_period_steps : 1),
      hash_(sc.hash),
      state_topic_(p, state_type(), state_topic(id), state_qos(mode)),
      state_writer_(p, state_topic_, offered(state_qos(mode))),
      state_readers_needed_(0) {
  for (const skein::VehicleSpec& v : sc.vehicles) {
    const std::vector<int> in = sc.state_inputs(v.id);
    state_readers_needed_ += std::count(in.begin(), in.end(), id) > 0 ? 1 : 0;
  }
  if (relayed) state_readers_needed_ = std::min(state_readers_needed_, 1);
  // The leader writes every follower's references (or, in the trajectory mode, its
  // trajectory once); when leadership can change, every vehicle can (a follower that
  // takes over writes to every other vehicle), from the start or from its first
  // publication to a follower (writes_references_from_start).
  const bool may_lead = sc.may_lead(id);
  trajectories_ = sc.controller.trajectory_references;
  if (trajectories_) {
    if (may_lead) {
      Topic t(p, trajectory_type(), trajectory_topic(), ref_qos(mode));
      Writer<skein_msg_LeaderTrajectory> w(p, t, offered(ref_qos(mode)));
      traj_.reset(new TrajWriter{std::move(t), std::move(w),
                                 WireTrajectory(horizon_samples_, static_cast<std::uint32_t>(sc.vehicles.size())), 0});
    }
    return;
  }
  if (may_lead)
    for (const skein::VehicleSpec& v : sc.vehicles)
      if (v.id != id) may_write_.insert(v.id);
  if (writes_references_from_start(sc, id, mode))
    for (int follower : may_write_) ref_writer(follower);
}

Outbox::RefWriter& Outbox::ref_writer(int follower) {
  auto it = refs_.find(follower);
  if (it != refs_.end()) return *it->second;
  if (!may_write_.count(follower))
    throw std::logic_error("vehicle " + std::to_string(id_) + " may not write references to vehicle " +
                           std::to_string(follower) + " (it may not lead, or that is itself or no vehicle of the scenario)");
  Topic t(participant_, ref_type(), ref_topic(follower), ref_qos(mode_));
  Writer<skein_msg_FormationReference> w(participant_, t, offered(ref_qos(mode_)));
  auto rw = std::unique_ptr<RefWriter>(
      new RefWriter{std::move(t), std::move(w), std::make_unique<WireReference>(horizon_samples_), 0});
  return *refs_.emplace(follower, std::move(rw)).first->second;
}

bool Outbox::publish(const skein::VehicleStateMsg& m) {
  if (!state_period_.due(m.step, StateFacts{m.role, m.mode, m.term, m.leader_lost, m.has_slot, m.slot_id, m.safety,
                                            m.avoiding_id}))
    return true;
  const auto send = [&](auto w) {
    to_wire(m, WireStamp{hash_, wall_ns()}, &w);
    if (counts_sent_) w.sequence_no = ++states_sent_;
    if (!state_writer_.write(w)) return false;
    count("states", state_writer_, state_cdr_bytes(compact_states()));
    return true;
  };
  return compact_states() ? send(skein_msg_CompactVehicleState{}) : send(skein_msg_VehicleState{});
}

bool Outbox::publish(const skein::FormationRefMsg& m) {
  RefWriter& rw = ref_writer(m.follower_id);
  to_wire(m, WireStamp{hash_, wall_ns()}, rw.wire->get(), knot_steps_);
  // Sent less often than issued, the wire's counter counts what was sent, so that a gap
  // still means a loss.
  if (leading_period_.active()) rw.wire->get()->sequence_no = ++rw.sent;
  if (!rw.writer.write(*rw.wire->get())) return false;
  count("references", rw.writer, reference_cdr_bytes(rw.wire->get()->p_W_m._length));
  return true;
}

bool Outbox::publish(const skein::LeaderTrajectoryMsg& m) {
  to_wire(m, WireStamp{hash_, wall_ns()}, traj_->wire.get(), knot_steps_);
  skein_msg_LeaderTrajectory& w = *traj_->wire.get();
  if (leading_period_.active()) w.sequence_no = ++traj_->sent;
  if (!traj_->writer.write(w)) return false;
  count("trajectories", traj_->writer, trajectory_cdr_bytes(w.p_W_m._length, w.slots._length));
  return true;
}

template <class W>
void Outbox::count(const char* kind, W& w, std::size_t cdr_bytes) {
  const int readers = w.remote_participants();
  const int copies = multicast_ ? std::min(readers, 1) : readers;
  std::lock_guard<std::mutex> lock(sent_mu_);
  sent_[kind].add(cdr_bytes, copies);
}

std::map<std::string, SendTally> Outbox::sent() const {
  std::lock_guard<std::mutex> lock(sent_mu_);
  return sent_;
}

int Outbox::publish_leading(const std::vector<skein::FormationRefMsg>& refs, const skein::LeaderTrajectoryMsg* traj) {
  int failed = 0;
  if (trajectories_) {
    if (!traj || !traj_) return 0;
    std::uint64_t assignment = static_cast<std::uint64_t>(traj->rebase_slot + 1);
    for (const auto& [vehicle, slot] : traj->slots)
      assignment = assignment * 1000003u + static_cast<std::uint64_t>(vehicle) * 10007u + static_cast<std::uint64_t>(slot);
    if (leading_period_.due(traj->issue_step, {traj->term, assignment})) failed += publish(*traj) ? 0 : 1;
  } else if (!refs.empty()) {
    std::uint64_t assignment = refs.size();
    for (const auto& r : refs)
      assignment = assignment * 1000003u + static_cast<std::uint64_t>(r.follower_id) * 10007u +
                   static_cast<std::uint64_t>(r.slot_id + 1);
    if (leading_period_.due(refs.front().issue_step, {refs.front().term, assignment}))
      for (const auto& r : refs) failed += publish(r) ? 0 : 1;
  }
  return failed;
}

bool Outbox::all_matched() const {
  if (state_writer_.matched() < state_readers_needed_) return false;
  if (traj_ && traj_->writer.matched() == 0) return false;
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

AsyncOutbox::Post AsyncOutbox::take_spare() {
  if (spare_.empty()) return Post{};
  Post p = std::move(spare_.back());
  spare_.pop_back();
  return p;
}

void AsyncOutbox::post(const skein::VehicleStateMsg& state, const std::vector<skein::FormationRefMsg>& refs,
                       const skein::LeaderTrajectoryMsg* traj) {
  Post p;
  {
    std::lock_guard<std::mutex> lock(mu_);
    p = take_spare();
  }
  p.state = state;  // the copy, outside the lock (vectors keep their capacity)
  const bool by_trajectory = out_.trajectory_mode();
  p.refs.resize(by_trajectory ? 0 : refs.size());
  for (std::size_t i = 0; i < p.refs.size(); ++i) p.refs[i] = refs[i];
  p.has_traj = by_trajectory && traj;
  if (p.has_traj) p.traj = *traj;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (queue_.size() >= kQueue) {
      spare_.push_back(std::move(queue_.front()));
      queue_.pop_front();
      ++superseded_;
    }
    queue_.push_back(std::move(p));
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

std::string AsyncOutbox::error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return error_;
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
    std::int64_t failed = 0;
    try {
      failed += out_.publish(p.state) ? 0 : 1;
      failed += out_.publish_leading(p.refs, p.has_traj ? &p.traj : nullptr);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mu_);
      error_ = std::string("publication failed: ") + e.what();
      queue_.clear();
      return;  // the control thread sees error() and stops
    }
    std::lock_guard<std::mutex> lock(mu_);
    dropped_ += failed;
    spare_.push_back(std::move(p));
  }
}

}  // namespace skein::dds
