// skein-agent: one vehicle of a swarm as one process: its embedded plant and controller
// (skein::Vehicle, unchanged from `skein sim`), talking to the others over Cyclone DDS.
//
//   start-up   announce presence; refuse a duplicate id or another scenario; wait until
//              every vehicle is ready; the leader publishes the common epoch.
//   lockstep   at step k wait for the step k-1 samples this vehicle reads, then step: the
//              same trajectories as `skein sim`, as fast as the processes go.
//   realtime   step k at epoch + k dt / speed on the wall clock with the latest samples;
//              stale inputs are handled by the controller's timeouts (mode in the state).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "skein/vehicle/vehicle.hpp"
#include "skein/link/blackbox.hpp"
#include "skein/link/send_rate.hpp"
#include "skein/process/process.hpp"
#include "skein/config/loader.hpp"
#include "skein/process/shell.hpp"
#include "skein/dds/outbox.hpp"
#include "skein/dds/rendezvous.hpp"
#include "skein/dds/sample_history.hpp"
#include "skein/dds/security.hpp"
#include "skein/dds/startup.hpp"

namespace sd = skein::dds;
namespace sp = skein::process;
namespace sa = skein;

namespace {

struct Options {
  std::string scenario;
  int id = -1;
  sd::JoinOptions dds;  // --mode, --domain, --security
  double speed = 1.0;
  double presence_timeout_s = 30.0;
  double step_timeout_s = 10.0;
  double start_delay_s = 0.5;
  int wait_monitors = 0;
  bool quiet = false;
  bool rejoin = false;          // join a flight under way (realtime)
  std::vector<double> from_m;   // rejoin: start here (x, y, z), in hover
  std::string blackbox;         // this vehicle's black box ("": OUT/blackbox/vehicle-<id>.csv)
  std::string out;              // the run folder ("": runs/<scenario>), as the monitor's --out
  bool no_blackbox = false;
  std::string ready_file;       // made once joined (sp::ReadyFile)
  double linger_s = 0.0;        // after the flight: wait this long at most for the monitors to leave
  bool relay = false;           // states from skein-relay's batches, not one topic per vehicle
  double phase = 0.0;           // realtime: step k starts at epoch + (k + phase) periods
};

template <class Msg>
const Msg* msg_of(const sd::Received<Msg>* r) {
  return r ? &r->msg : nullptr;
}

std::string join(const std::set<int>& s) {
  std::ostringstream o;
  for (int i : s) o << (o.tellp() > 0 ? "," : "") << i;
  return o.str();
}

class Agent {
 public:
  /// traffic: the file of what this process sends ("": none).
  Agent(const sa::Scenario& sc, const Options& o, sd::ClockMode mode, bool multicast, skein::BlackBox* box,
        std::string traffic)
      : sc_(sc),
        o_(o),
        mode_(mode),
        pp_(o.dds.domain, o.dds.credentials_or_null()),
        rv_(pp_, sd::Identity{false, o.id, sc.hash, mode, sc.may_lead(o.id), sp::run_started_ns()}),
        out_(pp_, sc, o.id, mode, o.relay, multicast),
        multicast_(multicast),
        traffic_path_(std::move(traffic)),
        send_rate_([&] {
          skein::SendRateParams p;
          p.base_steps = sc.state_period_steps;
          p.max_steps = mode == sd::ClockMode::Realtime ? std::max(sc.state_period_steps, sc.max_state_period_steps)
                                                        : sc.state_period_steps;
          p.window_steps = static_cast<int>(std::max(1LL, std::llround(1.0 / sc.control_dt_s)));  // a second of flight
          return p;
        }()),
        inputs_(sc.state_inputs(o.id)),
        net_(sc.network, sc.control_dt_s, sc.traffic(mode == sd::ClockMode::Lockstep)),
        keep_(sc.network_retention_steps()),
        states_(pp_, inputs_, mode, sc.hash, history_depth(mode), !o.relay),
        // Every vehicle may follow (after stepping down) when leadership can change; a lone
        // leader never does, and a reader for its own references would never be matched.
        refs_(pp_, sc.may_follow(o.id) ? std::vector<int>{o.id} : std::vector<int>{},
              mode, sc.hash, history_depth(mode), !sc.controller.trajectory_references),
        ws_(pp_),
        start_(o.from_m.size() == 3 ? std::optional<Eigen::Vector3d>(Eigen::Vector3d(o.from_m[0], o.from_m[1], o.from_m[2]))
                                    : std::nullopt),
        vehicle_(sc, o.id, nullptr, nullptr, start_ ? &*start_ : nullptr),
        box_(box) {
    // reference_mode trajectory: this follower makes its reference from the leader's trajectory.
    if (sc.controller.trajectory_references && sc.may_follow(o.id))
      refs_.take_trajectories(pp_, mode, sa::ReferenceMaker(sc.schedule()));
    if (o.relay && !inputs_.empty()) states_.take_batches(pp_, mode);
    if (mode == sd::ClockMode::Lockstep) {  // in real time a step takes what has come: no waiting on data
      states_.attach(ws_);
      refs_.attach(ws_);
    }
    states_.check_plausible(&plausibility_);
    refs_.check_plausible(&plausibility_);
    refs_.read_knots(sd::Knots{sc.controller.reference_knot_steps, sc.control_dt_s});
    const auto owner = [this](int id) { return rv_.owner(id); };
    states_.bind_writers(owner);
    refs_.bind_writers(owner);
  }

  std::size_t history_depth(sd::ClockMode mode) const {
    if (mode == sd::ClockMode::Lockstep) return 1u << 20;
    return net_.active() ? static_cast<std::size_t>(keep_) : 4u;
  }

  /// The network model (network.hpp) between another vehicle and this one: the sample of
  /// `from` this vehicle reads at step k (the newest delivered by then), if it has come.
  /// `wanted` is set to its step (-1: none is due).
  template <class History>
  auto impaired_at(const History& h, int topic_id, int from, sa::TopicClass c, std::int64_t k, std::int64_t* wanted) {
    *wanted = net_.newest_visible(from, o_.id, c, k);
    if (*wanted < k - keep_) *wanted = -1;  // older than any controller uses: as good as none
    return *wanted >= 0 ? h.at(topic_id, *wanted, from) : nullptr;
  }

  /// Lockstep under the network model: the reference this follower reads at step k, the
  /// one the model delivers on the link from the leader of its view (as skein sim's bus).
  /// That leader published one at that step only if its state of the step says it led
  /// (with the election on; else the only leader always does): *pending while the state
  /// or the reference is still to come.
  const sa::FormationRefMsg* lockstep_reference(std::int64_t k, bool* pending) {
    std::int64_t wanted = 0;
    const auto* r = impaired_at(refs_, o_.id, leader(), sa::TopicClass::References, k, &wanted);
    *pending = false;
    if (r || wanted < 0) return msg_of(r);
    if (sc_.controller.election) {
      const auto* s = states_.at(leader(), wanted);
      if (!s || s->msg.role != sa::Role::Leader) {
        *pending = !s;
        return nullptr;
      }
    }
    *pending = true;
    return nullptr;
  }

  int run() {
    if (const int rc = rendezvous(); rc != 0) return rc;
    const int rc = mode_ == sd::ClockMode::Lockstep ? fly_lockstep() : fly_realtime();
    report();
    if (rc == sp::kExitInterrupted && scenario_leader() && !rv_.stop_commanded()) {
      // The leader stopped by a signal stops the swarm (the followers would lose their reference).
      sd::Mission stop = mission_;
      stop.stop = true;
      rv_.publish_mission(stop);
      sp::log("published the stop command to the swarm");
    }
    linger();
    return rc;
  }

 private:
  /// The scenario's leader: it publishes the mission. Who flies as leader can change
  /// (leadership.hpp): follower() and leader() are the vehicle's current view.
  bool scenario_leader() const { return sc_.spec(o_.id).role == sa::Role::Leader; }

  /// --linger: stays in the swarm (its last samples served) until no monitor is left, so
  /// that where the first process to end stops the rest (docker compose
  /// --abort-on-container-exit) the monitor ends first, with its record written.
  void linger() {
    if (o_.linger_s <= 0.0) return;
    const std::int64_t until = sd::wall_ns() + static_cast<std::int64_t>(o_.linger_s * 1e9);
    for (;;) {
      rv_.poll();
      if (rv_.present_monitors() == 0 || sp::stop_requested()) return;
      if (sd::wall_ns() > until) {
        sp::log("--linger: a monitor is still present after %.1f s; leaving", o_.linger_s);
        return;
      }
      usleep(50000);
    }
  }
  bool follower() const { return vehicle_.role() == sa::Role::Follower; }
  int leader() const { return vehicle_.controller_state().view.leader; }

  int check_swarm() {
    rv_.set_leader(vehicle_.controller_state().view.leader);  // the only one whose stop is obeyed
    if (const std::string refusal = rv_.poll(); !refusal.empty()) {
      sp::log("%s", refusal.c_str());
      return sp::kExitBadInput;
    }
    if (rv_.mission(); rv_.stop_commanded()) {
      sp::log("the leader stopped the swarm");
      return sp::kExitInterrupted;
    }
    for (const std::string& w : rv_.take_warnings()) sp::log("%s", w.c_str());
    return 0;
  }

  int rendezvous() {
    std::set<int> all;
    for (const auto& v : sc_.vehicles) all.insert(v.id);
    rv_.announce(false);
    if (const std::string e = ready_.mark(); !e.empty()) sp::log("warning: --ready-file: %s", e.c_str());
    const auto deadline = sd::wall_ns() + static_cast<std::int64_t>(o_.presence_timeout_s * 1e9);
    std::int64_t ready_at = 0;
    bool published = false;
    // The references this vehicle may read come from a writer that exists before the flight
    // only if another vehicle creates one then (sd::writes_references_from_start); the
    // scenario's leader in real time reads its own only from an heir that has taken over.
    const bool refs_writer_at_start = std::any_of(sc_.vehicles.begin(), sc_.vehicles.end(), [&](const sa::VehicleSpec& v) {
      return v.id != o_.id && sd::writes_references_from_start(sc_, v.id, mode_);
    });
    sp::log("vehicle %d (%s) waiting for the swarm: vehicles %s, %s mode", o_.id,
            sa::to_string(sc_.spec(o_.id).role), join(all).c_str(), sd::to_string(mode_));
    for (;;) {
      if (sp::stop_requested()) return sp::kExitInterrupted;
      if (const int rc = check_swarm(); rc != 0) return rc;
      const std::int64_t now = sd::wall_ns();
      // Rejoining a flight under way: some peers may be gone for good, so their topics never
      // match; the mission (transient-local) is all it needs.
      if (ready_at == 0 && (o_.rejoin || (states_.all_matched() && (!refs_writer_at_start || refs_.all_matched()) &&
                                          out_.all_matched()))) {
        ready_at = now;
        rv_.announce(true);
      }
      // A settle time after ready before flying: long enough to hear of an earlier
      // process with the same id or another scenario (transient-local presence).
      const bool settled = ready_at != 0 && now - ready_at > 300'000'000;
      if (settled && scenario_leader() && !o_.rejoin && !published && rv_.ready_vehicles() == all &&
          rv_.ready_monitors() >= o_.wait_monitors) {
        // The mission must reach everyone before its epoch: over a slow link, twice the
        // slowest latency heard (offsets included) plus 0.2 s, when that is longer.
        const std::int64_t delay_ns = std::max(static_cast<std::int64_t>(o_.start_delay_s * 1e9),
                                               2 * rv_.slowest_peer_latency_ns() + 200'000'000);
        rv_.publish_mission(sd::Mission{now + delay_ns, mode_, o_.speed});
        published = true;
      }
      if (settled) {
        if (const auto m = rv_.mission()) {
          mission_ = *m;
          sp::log("mission: step 0 at epoch %" PRId64 " ns (in %.3f s), speed %.3g", m->start_epoch_ns,
                  static_cast<double>(m->start_epoch_ns - now) * 1e-9, m->speed);
          return 0;
        }
      }
      for (const std::string& w : rv_.take_warnings()) sp::log("%s", w.c_str());
      if (now > deadline) {
        std::set<int> missing, unready;
        const auto present = rv_.present_vehicles(), ready = rv_.ready_vehicles(), left = rv_.departed_vehicles();
        for (int i : all) {
          if (!present.count(i) && !left.count(i)) missing.insert(i);
          else if (present.count(i) && !ready.count(i)) unready.insert(i);
        }
        sp::log("timed out after %.1f s waiting for the swarm: missing vehicles [%s], left (their process ended) "
                "[%s], present but not ready [%s], monitors ready %d of %d. On a shared link narrower than %.0f "
                "kbit/s (this swarm's data in steady flight by %s; discovery needs more at start-up) it cannot "
                "assemble",
                o_.presence_timeout_s, join(missing).c_str(), join(left).c_str(), join(unready).c_str(),
                rv_.ready_monitors(), o_.wait_monitors, sc_.data_kbit_per_s(multicast_), multicast_ ? "multicast" : "unicast");
        return sp::kExitError;
      }
      usleep(10000);
    }
  }

  bool publish_all(const sa::VehicleStateMsg& m) {
    while (!out_.publish(m))
      if (sp::stop_requested()) return false;
    if (out_.trajectory_mode()) {
      if (const sa::LeaderTrajectoryMsg* t = vehicle_.trajectory())
        while (!out_.publish(*t))
          if (sp::stop_requested()) return false;
      return true;
    }
    for (const auto& r : vehicle_.references())
      while (!out_.publish(r))
        if (sp::stop_requested()) return false;
    return true;
  }

  void progress(std::int64_t k, std::int64_t last) {
    if (k % kTrafficEverySteps == 0) write_traffic();
    if (o_.quiet) return;
    const std::int64_t every = std::max<std::int64_t>(1, last / 10);
    if (k % every == 0 || k == last)
      sp::log("step %" PRId64 " of %" PRId64 " (t = %.1f s)", k, last,
              static_cast<double>(k) * sc_.control_dt_s);
  }

  int fly_lockstep() {
    sd::sleep_until_wall(mission_.start_epoch_ns);
    const std::int64_t last = sc_.steps();
    for (std::int64_t k = 0; k <= last; ++k) {
      const std::int64_t t_step = sd::wall_ns();  // the wait for this step's inputs begins
      sa::Inbox inbox;
      if (k > 0) {
        const std::int64_t t_wait = sd::wall_ns();
        // The vehicles whose step k-1 sample is still missing (the leader for the reference);
        // under an impaired network, the sample the network delivers by step k.
        auto missing = [&] {
          std::set<int> waiting;
          std::int64_t wanted = 0;
          for (int j : inputs_)
            if (net_.active() ? !impaired_at(states_, j, j, sa::TopicClass::States, k, &wanted) && wanted >= 0
                              : !states_.at(j, k - 1))
              waiting.insert(j);
          if (follower()) {
            if (net_.active()) {
              bool pending = false;
              lockstep_reference(k, &pending);
              if (pending) waiting.insert(leader());
            } else {
              const sa::FormationRefMsg* ref = msg_of(refs_.at_or_before(o_.id, k - 1));
              if (!ref || ref->issue_step != k - 1) waiting.insert(leader());
            }
          }
          return waiting;
        };
        for (;;) {
          states_.poll();
          refs_.poll();
          if (missing().empty()) break;  // an empty std::set does not allocate
          if (sp::stop_requested()) return sp::kExitInterrupted;
          if (sd::wall_ns() - t_wait > 100'000'000)  // stalled: has the leader stopped the swarm?
            if (const int rc = check_swarm(); rc != 0) return rc;
          if (sd::wall_ns() - t_wait > static_cast<std::int64_t>(o_.step_timeout_s * 1e9)) {
            sp::log("no step %" PRId64 " sample from vehicle(s) [%s] for %.1f s; stopping", k - 1,
                    join(missing()).c_str(), o_.step_timeout_s);
            return sp::kExitError;
          }
          ws_.wait(DDS_MSECS(50));
          ++path_.wakeups;
        }
        if (net_.active()) {
          std::int64_t wanted = 0;
          bool pending = false;
          if (follower()) inbox.reference = lockstep_reference(k, &pending);
          for (int j : inputs_)
            if (const auto* r = impaired_at(states_, j, j, sa::TopicClass::States, k, &wanted)) inbox.states.push_back(&r->msg);
        } else {
          if (follower()) inbox.reference = msg_of(refs_.at_or_before(o_.id, k - 1));
          for (std::size_t i = 0; i < inputs_.size(); ++i) inbox.states.push_back(&states_.at(inputs_[i], k - 1)->msg);
        }
      }
      const std::int64_t t_inputs = sd::wall_ns();
      const sa::VehicleStateMsg& msg = vehicle_.control(k, inbox);
      if (diverged(msg)) return sp::kExitError;
      note_mode(msg);
      const std::int64_t t_control = sd::wall_ns();
      if (!publish_all(msg)) return sp::kExitInterrupted;
      const std::int64_t t_published = sd::wall_ns();
      path_.wait_ns += t_inputs - t_step;
      path_.control_ns += t_control - t_inputs;
      path_.publish_ns += t_published - t_control;
      record(msg, inbox);
      if (k < last) vehicle_.advance();
      states_.drop_before(net_.active() ? k - keep_ : k - 1);
      refs_.drop_before(net_.active() ? k - keep_ : k - 1);
      progress(k, last);
      if (k % 200 == 0)
        if (const int rc = check_swarm(); rc != 0) return rc;
      path_.rest_ns += sd::wall_ns() - t_published;  // black box, plant, bookkeeping
      steps_ = k + 1;
    }
    return sp::kExitPass;
  }

  int fly_realtime() {
    const std::int64_t last = sc_.steps();
    const auto period_ns = static_cast<std::int64_t>(sc_.control_dt_s / mission_.speed * 1e9);
    const std::int64_t check_every = std::max<std::int64_t>(1, 200'000'000 / std::max<std::int64_t>(1, period_ns));
    const auto phase_ns = static_cast<std::int64_t>(o_.phase * static_cast<double>(period_ns));
    async_.emplace(out_);
    // Rejoining: from the next step due on the mission's clock.
    const std::int64_t first =
        o_.rejoin ? std::clamp<std::int64_t>((sd::wall_ns() - mission_.start_epoch_ns) / period_ns + 1, 0, last) : 0;
    if (first > 0) sp::log("rejoining the flight at step %" PRId64 " (t = %.2f s)", first, static_cast<double>(first) * sc_.control_dt_s);
    if (phase_ns > 0) sp::log("stepping at phase %.4f of the control period (%.3f ms after the swarm's instant)", o_.phase,
                              static_cast<double>(phase_ns) * 1e-6);
    for (std::int64_t k = first; k <= last; ++k) {
      // One wake-up per step: the step uses the newest sample of each input at t_k, so it
      // sleeps until then and takes what has come. (Waking on every arrival costs a context
      // switch and a take of every reader per sample: in a 24-vehicle swarm, most of an
      // agent's CPU.) A sample's latency here is its age at use;
      // the monitor still takes on arrival and measures the hop (docs/performance.md).
      const std::int64_t t_k = mission_.start_epoch_ns + k * period_ns + phase_ns;
      states_.set_now_step(k);  // samples from further ahead than plausible are refused
      refs_.set_now_step(k);
      while (sd::wall_ns() < t_k) {
        if (sp::stop_requested()) return sp::kExitInterrupted;
        sd::sleep_until_wall(t_k);
      }
      if (sp::stop_requested()) return sp::kExitInterrupted;
      states_.poll();
      refs_.poll();
      sa::Inbox inbox;
      if (net_.active()) {
        // The receiving side holds each sample until the network model delivers it.
        auto due = [&](int from, sa::TopicClass c) {
          return [this, from, c, k](std::int64_t s) {
            const std::int64_t v = net_.visible_step(from, o_.id, c, s);
            return v >= 0 && v <= k;
          };
        };
        inbox.reference =
            follower() ? msg_of(refs_.newest_where(o_.id, due(leader(), sa::TopicClass::References), leader())) : nullptr;
        for (int j : inputs_)
          if (const auto* r = states_.newest_where(j, due(j, sa::TopicClass::States))) inbox.states.push_back(&r->msg);
      } else {
        // The view's leader's newest (two may publish while a partition lasts).
        inbox.reference = follower() ? msg_of(refs_.newest_where(o_.id, [](std::int64_t) { return true; }, leader())) : nullptr;
        // However old: the controller judges each by the latency it measures on the link.
        for (int j : inputs_)
          if (const auto* r = states_.latest(j)) inbox.states.push_back(&r->msg);
      }
      const sa::VehicleStateMsg& msg = vehicle_.control(k, inbox);
      if (diverged(msg)) return sp::kExitError;
      note_mode(msg);
      outgoing_ = msg;  // with this process's timing so far, for the monitor's overload report
      outgoing_.missed_deadlines = static_cast<std::uint32_t>(missed_);
      outgoing_.max_lateness_ms = max_late_ms_;
      async_->post(outgoing_, vehicle_.references(), vehicle_.trajectory());
      record(outgoing_, inbox);
      if (const std::string e = async_->error(); !e.empty()) {
        sp::log("%s; stopping", e.c_str());
        return sp::kExitError;
      }
      if (k < last) vehicle_.advance();
      refs_.drop_before(net_.active() ? k - keep_ : k);
      if (const std::int64_t late = sd::wall_ns() - (t_k + period_ns); late > 0) {
        ++missed_;
        max_late_ms_ = std::max(max_late_ms_, static_cast<double>(late) * 1e-6);
      }
      follow_the_channel(k);
      progress(k, last);
      if (k % check_every == 0)  // about five times a wall second
        if (const int rc = check_swarm(); rc != 0) return rc;
      steps_ = k + 1;
    }
    return sp::kExitPass;
  }

  /// Real time: the state's send period follows the loss this vehicle hears
  /// (send_rate.hpp), once a window; its changes are logged (the first 20) and counted.
  void follow_the_channel(std::int64_t k) {
    period_steps_sum_ += send_rate_.period();
    ++period_steps_n_;
    if (!send_rate_.active()) return;
    for (int j : inputs_)  // each new state's age when first seen
      if (const auto* r = states_.latest(j); r && r->msg.step > newest_seen_[j]) {
        newest_seen_[j] = r->msg.step;
        queueing_.add(static_cast<double>(k - r->msg.step) * sc_.control_dt_s);
      }
    if (k == 0 || k % send_rate_.window_steps() != 0) return;
    const int before = send_rate_.period();
    const int now = send_rate_.observe(states_.received(), states_.lost(), queueing_.end_window());
    if (now == before) return;
    out_.set_state_period(now);
    if (send_rate_.changes() <= 20)
      sp::log("send rate: in the last %.2f s %.1f %% of the neighbours' states were lost and they came %.0f ms later "
              "than their best: the state now goes out every %d steps (was %d)%s",
              static_cast<double>(send_rate_.window_steps()) * sc_.control_dt_s, 100.0 * send_rate_.last_loss(),
              1e3 * send_rate_.last_delay_s(), now, before,
              send_rate_.changes() == 20 ? " (further changes are not logged)" : "");
  }

  /// What this process has sent (Outbox::sent), as JSON in traffic_path_, rewritten whole
  /// (beside, then renamed over) every kTrafficEverySteps and at the end: a killed process
  /// leaves its last figures. skein run sums them into summary.json's traffic.
  static constexpr std::int64_t kTrafficEverySteps = 100;
  void write_traffic() {
    if (traffic_path_.empty()) return;
    nlohmann::json topics = nlohmann::json::object();
    for (const auto& [kind, t] : out_.sent())
      topics[kind] = {{"samples", t.samples}, {"datagrams", t.datagrams}, {"bytes", t.bytes}};
    const nlohmann::json j = {{"vehicle", o_.id},
                              {"pid", static_cast<long>(getpid())},
                              {"delivery", multicast_ ? "multicast" : "unicast"},
                              {"mission_epoch_ns", mission_.start_epoch_ns},
                              {"written_ns", sd::wall_ns()},
                              {"steps", steps_},
                              {"state_period",
                               {{"steps", send_rate_.period()},
                                {"mean_steps", period_steps_n_ > 0 ? static_cast<double>(period_steps_sum_) /
                                                                         static_cast<double>(period_steps_n_)
                                                                   : static_cast<double>(send_rate_.period())},
                                {"changes", send_rate_.changes()}}},
                              {"topics", topics}};
    const std::string tmp = traffic_path_ + ".part";
    std::ofstream(tmp) << j.dump(1) << '\n';
    if (std::rename(tmp.c_str(), traffic_path_.c_str()) != 0 && !traffic_failed_) {
      traffic_failed_ = true;
      sp::log("warning: writing %s failed (%s); the flight goes on without it", traffic_path_.c_str(), std::strerror(errno));
    }
  }

  /// A diverged flight stops here: nothing non-finite is published or recorded.
  bool diverged(const sa::VehicleStateMsg& m) const {
    if (sa::all_finite(m)) return false;
    sp::log("error: step %" PRId64 " (t = %.2f s): this vehicle's state is not finite: the flight diverged; stopping",
            m.step, m.t_s);
    return true;
  }

  /// The step into the black box (its inputs' ages beside the state).
  void record(const sa::VehicleStateMsg& m, const sa::Inbox& in) {
    if (!box_) return;
    skein::StepInputs s;
    s.wall_ns = sd::wall_ns();
    if (in.reference) s.reference_age_s = static_cast<double>(m.step - in.reference->issue_step) * sc_.control_dt_s;
    for (const sa::VehicleStateMsg* o : in.states) {
      s.oldest_state_age_s = std::max(s.oldest_state_age_s, static_cast<double>(m.step - o->step) * sc_.control_dt_s);
      ++s.states_used;
    }
    if (!box_->write(m, s) && !box_failed_) {
      box_failed_ = true;
      sp::log("warning: writing the black box %s failed (%s); the flight goes on without it", box_->path().c_str(),
              std::strerror(errno));
    }
  }

  /// Logs every change of mode (tracking / extrapolating / hover) with the reference's age.
  void note_mode(const sa::VehicleStateMsg& m) {
    if (vehicle_.leadership_event() == sa::LeadershipEvent::TookOver) {
      sp::log("leader lost: took the lead with term %u at step %" PRId64 " (t = %.2f s)", m.term, m.step, m.t_s);
      // The mission sample lived with the old leader's writer: hold it for late joiners.
      rv_.publish_mission(mission_);
    }
    else if (vehicle_.leadership_event() == sa::LeadershipEvent::SteppedDown)
      sp::log("a stronger leader (term %u) is flying: stepped down at step %" PRId64 " (t = %.2f s)", m.term, m.step, m.t_s);
    if (m.step > 0 && m.mode != flight_mode_) {
      const sa::FormationRefMsg* r = follower() ? msg_of(refs_.latest(o_.id)) : nullptr;
      sp::log("mode %s -> %s at step %" PRId64 " (t = %.2f s; reference age %.2f s)", sa::to_string(flight_mode_),
              sa::to_string(m.mode), m.step, m.t_s,
              r ? static_cast<double>(m.step - r->issue_step) * sc_.control_dt_s : -1.0);
    }
    flight_mode_ = m.mode;
    // The safety filter's infeasible stretches, where its guarantee stops speaking: the
    // first 20 are logged, all of them counted in the summary.
    const bool fallback = m.safety == sa::SafetyState::Fallback;
    if (fallback && !in_fallback_ && ++fallbacks_ <= 20)
      sp::log("safety filter: barriers infeasible at step %" PRId64 " (t = %.2f s): braking along every line of sight%s",
              m.step, m.t_s, fallbacks_ == 20 ? " (further ones are not logged)" : "");
    in_fallback_ = fallback;
  }

  void report() {
    if (async_) {
      async_->finish();
      dropped_ = async_->dropped();
      superseded_ = async_->superseded();
    }
    write_traffic();
    const sd::TopicStats s = states_.stats(), r = refs_.stats();
    for (const auto& why : states_.rejections()) sp::log("%s", why.c_str());
    for (const auto& why : refs_.rejections()) sp::log("%s", why.c_str());
    if (rv_.refused_commands() > 0)
      sp::log("mission commands refused (forged origin, or a stop not from the leader): %" PRId64,
              rv_.refused_commands());
    for (const sd::TopicStats* t : {&s, &r})
      for (const auto& [reason, n] : t->rejected_by_reason)
        sp::log("%s: %" PRId64 " samples rejected: %s", t->topic.c_str(), n, reason.c_str());
    sp::log("done: %" PRId64 " steps; missed deadlines %" PRId64 " (%.2f%%); dropped writes %" PRId64
            "; superseded posts %" PRId64 "; states received %" PRId64 " rejected %" PRId64 " lost %" PRId64
            "; references received %" PRId64 " rejected %" PRId64 " lost %" PRId64,
            steps_, missed_, steps_ ? 100.0 * static_cast<double>(missed_) / static_cast<double>(steps_) : 0.0,
            dropped_, superseded_, s.received, s.rejected, s.lost, r.received, r.rejected, r.lost);
    if (out_.held_back() > 0)
      sp::log("leading steps whose references the send period held back (dds.reference_period_steps %d): %" PRId64,
              sc_.reference_period_steps, out_.held_back());
    if (out_.states_held_back() > 0)
      sp::log("states the send period held back (dds.state_period_steps %d): %" PRId64, sc_.state_period_steps,
              out_.states_held_back());
    if (mode_ == sd::ClockMode::Lockstep && steps_ > 0) {
      // The per-step critical path as this vehicle saw it: waiting for the others' samples
      // (their control, publication and the DDS hop), its own control, its publication.
      const double flight_s = static_cast<double>(sd::wall_ns() - mission_.start_epoch_ns) * 1e-9;
      const double n = static_cast<double>(steps_);
      sp::log("lockstep: %" PRId64 " steps in %.3f s wall = %.1f simulated s per wall s; per step: waiting for "
              "inputs %.1f us (%.2f wake-ups), control %.1f us, publishing %.1f us, black box and plant %.1f us",
              steps_, flight_s, n * sc_.control_dt_s / std::max(1e-9, flight_s), 1e-3 * static_cast<double>(path_.wait_ns) / n,
              static_cast<double>(path_.wakeups) / n, 1e-3 * static_cast<double>(path_.control_ns) / n, 1e-3 * static_cast<double>(path_.publish_ns) / n,
              1e-3 * static_cast<double>(path_.rest_ns) / n);
    }
    sp::log("resources: %s", sp::resources_text(static_cast<double>(sd::wall_ns() - started_ns_) * 1e-9).c_str());
    if (steps_ > 0 && 100 * missed_ > steps_)
      sp::log("warning: missed %.1f%% of the control deadlines (worst %.1f ms late): this machine is overloaded "
              "for this swarm at this speed",
              100.0 * static_cast<double>(missed_) / static_cast<double>(steps_), max_late_ms_);
    // What a vehicle never receives (a leader's references) is "none", not a NaN.
    auto ages = [](const sd::TopicStats& t) {
      if (t.latency_us.empty()) return std::string("none");
      char b[64];
      std::snprintf(b, sizeof b, "p50 %.0f p99 %.0f", t.latency_percentile_us(0.5), t.latency_percentile_us(0.99));
      return std::string(b);
    };
    if (s.received > 0 || r.received > 0)
      sp::log("age at use, publication to the step that takes it (us): states %s; references %s", ages(s).c_str(),
              ages(r).c_str());
  }

  const sa::Scenario& sc_;
  Options o_;
  sd::ClockMode mode_;
  sd::Participant pp_;
  sd::Rendezvous rv_;
  sp::ReadyFile ready_{o_.ready_file};
  sd::Outbox out_;
  bool multicast_;
  std::string traffic_path_;
  bool traffic_failed_ = false;
  skein::SendRate send_rate_;
  skein::QueueingDelay queueing_;
  std::map<int, std::int64_t> newest_seen_;  // per neighbour, the step of its newest state seen
  std::int64_t period_steps_sum_ = 0, period_steps_n_ = 0;  // the state period of every step flown, summed; the steps
  std::vector<int> inputs_;
  sa::Network net_;
  std::int64_t keep_;
  sd::StateHistory states_;
  sd::RefHistory refs_;
  sd::WaitSet ws_;
  std::optional<sd::AsyncOutbox> async_;  // realtime: publication off the control thread
  std::optional<Eigen::Vector3d> start_;
  sa::Vehicle vehicle_;
  sd::Mission mission_;
  sa::Mode flight_mode_ = sa::Mode::Tracking;
  bool in_fallback_ = false;
  int fallbacks_ = 0;
  std::int64_t steps_ = 0, missed_ = 0, dropped_ = 0, superseded_ = 0;
  double max_late_ms_ = 0.0;
  sa::VehicleStateMsg outgoing_;
  const std::int64_t started_ns_ = sd::wall_ns();
  struct {
    std::int64_t wait_ns = 0, control_ns = 0, publish_ns = 0, rest_ns = 0, wakeups = 0;  // lockstep, summed over the steps
  } path_;
  skein::BlackBox* box_;
  bool box_failed_ = false;
  const sa::Plausibility plausibility_ = sa::Plausibility::of(sc_);
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-agent: one quadrotor of a skein swarm as one process (plant + controller),\n"
               "exchanging states and formation references over Cyclone DDS.\n"
               "Exit status: 0 flown, 2 bad input or refused by the swarm, 3 runtime error, 130 stopped."};
  Options o;
  app.add_option("--scenario", o.scenario, "Scenario file (every process of a swarm loads the same one)")
      ->required();
  app.add_option("--id", o.id, "Vehicle id to fly (a vehicle of the scenario)")->required();
  app.add_option("--speed", o.speed, "Realtime: simulated seconds per wall second")
      ->check(sp::finite_in(0, 1000, true))
      ->capture_default_str();
  app.add_option("--presence-timeout", o.presence_timeout_s, "Seconds to wait for the whole swarm at start-up")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout_s, "Lockstep: seconds to wait for one step's inputs")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_option("--start-delay", o.start_delay_s, "Leader: seconds from the mission to step 0")
      ->check(sp::finite_in(0, 3600))
      ->capture_default_str();
  app.add_option("--wait-monitors", o.wait_monitors, "Leader: monitors that must be ready before the start")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--ready-file", o.ready_file, "Made once this agent has joined the swarm (its DDS endpoints exist and its\n"
                                               "presence is announced), removed at exit: a container's healthcheck");
  app.add_option("--linger", o.linger_s, "After the flight, stay until no monitor is left, at most this many seconds\n"
                                         "(docker compose --abort-on-container-exit then ends with the monitor's status)")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "No progress lines");
  app.add_flag("--relay", o.relay, "Read the other vehicles' states from skein-relay's batches (skein_states), one\n"
                                   "sample for many, instead of one topic per vehicle (docs/scale.md)");
  app.add_option("--phase", o.phase, "Realtime: start each step this fraction of a control period after the swarm's\n"
                                     "common instant, so that the vehicles of one host do not all wake at once")
      ->check(sp::finite_in(0, 1))
      ->capture_default_str();
  app.add_flag("--rejoin", o.rejoin, "Join a real-time flight under way (a restarted vehicle): reads the running mission, "
                                     "flies from --from (or its start position) to its slot");
  app.add_option("--from", o.from_m, "Rejoin: where the vehicle starts, x,y,z in m (world)")
      ->delimiter(',')
      ->expected(3)
      ->check(sp::finite_in(-100000, 100000));
  app.add_option("--blackbox", o.blackbox, "This vehicle's black box, one CSV line per step (default\n"
                                           "runs/<scenario name>/blackbox/vehicle-<id>.csv; --rejoin appends to it)");
  app.add_flag("--no-blackbox", o.no_blackbox, "Write no black box")->excludes("--blackbox");
  app.add_option("--out", o.out, "The run folder its black box goes into, DIR/blackbox/vehicle-<id>.csv, and what it\n"
                                 "sends, DIR/traffic/vehicle-<id>.<pid>.json (default runs/<scenario name>): give the monitor's --out, and the record stays together")
      ->excludes("--blackbox")
      ->excludes("--no-blackbox");
  sd::add_join_options(app, &o.dds, "Clock: lockstep (deterministic, = skein sim) or realtime",
                      "Fly with DDS Security: the key folder of `skein keys` (this vehicle's\n"
                      "identity vehicle-<id>, the CAs, governance and permissions)");
  if (const auto rc = sp::parse_command_line(app, argc, argv)) return *rc;

  sp::set_log_name("skein-agent " + std::to_string(o.id));
  const std::optional<sa::Scenario> loaded = skein::config::load_scenario_or_log(o.scenario);
  if (!loaded) return sp::kExitBadInput;
  const sa::Scenario& sc = *loaded;
  if (o.relay && !o.dds.security.empty()) {
    sp::log("error: --relay with --security: a relay's batches carry states it may not sign, and the swarm's "
            "permissions bind each state to its vehicle (docs/security.md); fly a secure swarm without --relay");
    return sp::kExitBadInput;
  }
  if (const std::string e = sd::relay_refusal(sc); o.relay && !e.empty()) {
    sp::log("error: --relay with %s", e.c_str());
    return sp::kExitBadInput;
  }
  if (o.phase > 0 && o.dds.mode != "realtime") {
    sp::log("error: --phase is for --mode realtime (a lockstep step starts when its inputs have come)");
    return sp::kExitBadInput;
  }
  if (o.rejoin && o.dds.mode != "realtime") {
    sp::log("error: --rejoin needs --mode realtime (in lockstep the others cannot wait for a vehicle that was gone)");
    return sp::kExitBadInput;
  }
  if (std::none_of(sc.vehicles.begin(), sc.vehicles.end(), [&](const auto& v) { return v.id == o.id; })) {
    sp::log("error: %s: vehicle id %d is not in the scenario", o.scenario.c_str(), o.id);
    return sp::kExitBadInput;
  }
  const std::optional<std::string> uri = sd::start(&o.dds, sd::vehicle_identity(o.id), sc);
  if (!uri) return sp::kExitBadInput;
  sp::log("scenario %s (%016" PRIx64 "), DDS domain %d, config %s, %s", sc.name.c_str(), sc.hash, o.dds.domain,
          uri->c_str(), o.dds.security_text().c_str());
  return sp::run_guarded([&] {
    std::optional<skein::BlackBox> box;
    std::string traffic;
    if (!o.no_blackbox) {
      const std::string folder = o.out.empty() ? "runs/" + sc.name : o.out;
      box.emplace(o.blackbox.empty() ? folder + "/blackbox/vehicle-" + std::to_string(o.id) + ".csv" : o.blackbox, o.rejoin);
      sp::log("black box %s", box->path().c_str());
      // One file per process (a restarted vehicle's second process counts apart), in the
      // run folder: none for a black box given by path.
      if (o.blackbox.empty()) {
        std::filesystem::create_directories(folder + "/traffic");
        traffic = folder + "/traffic/vehicle-" + std::to_string(o.id) + "." + std::to_string(getpid()) + ".json";
      }
    }
    // --multicast has swapped in the multicast configuration (or been refused): the URI says.
    Agent agent(sc, o, o.dds.clock(), sp::delivers_by_multicast(*uri), box ? &*box : nullptr,
                std::move(traffic));
    const int rc = agent.run();
    if (rc == sp::kExitInterrupted) sp::log("stopped by signal");
    return rc;
  });
}
