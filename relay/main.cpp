// skein-relay: gathers the states of a set of vehicles from their own topics and publishes
// them together on skein_states, one sample for many (docs/scale.md, "The relay"). Agents
// started with --relay read the batches instead of one topic per vehicle: a swarm that
// reads all-to-all then moves O(N) datagrams a step instead of N(N - 1).
//
//   start-up   a reader per vehicle of its set; the batch writer is made only once every
//              reader has matched its vehicle's writer, so an agent whose batch reader has
//              matched knows that every state will reach it;
//   flight     states are checked (from_wire, scenario hash), held and published as the
//              gathering rule says (link/gathering.hpp);
//   end        once every vehicle has sent its last step, or fallen silent after another did.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <map>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>

#include "skein/config/loader.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"
#include "skein/dds/sample_history.hpp"
#include "skein/dds/startup.hpp"
#include "skein/link/gathering.hpp"
#include "skein/process/process.hpp"
#include "skein/process/shell.hpp"

namespace sd = skein::dds;
namespace sp = skein::process;

namespace {

struct Options {
  std::string scenario;
  int id = 0;
  std::vector<int> vehicles;  // empty: every vehicle of the scenario
  sd::JoinOptions dds;
  double window_ms = -1.0;    // < 0: half the control period
  double presence_timeout_s = 30.0;
  double silent_s = 1.0;
  bool quiet = false;
};

constexpr std::uint32_t kMaxPerBatch = 1000;  // the IDL's bound

class Relay {
 public:
  Relay(const skein::Scenario& sc, const Options& o, std::vector<int> ids, skein::GatherRule rule)
      : sc_(sc), o_(o), ids_(std::move(ids)), pp_(o.dds.domain), ws_(pp_), gathering_(ids_, rule) {
    for (int id : ids_) {
      auto s = std::make_unique<Source>();
      s->id = id;
      s->topic.emplace(pp_, sd::state_type(), sd::state_topic(id), sd::state_qos(o.dds.clock()));
      s->reader.emplace(pp_, *s->topic, sd::state_qos(o.dds.clock()));
      ws_.attach(s->reader->get());
      sources_.push_back(std::move(s));
    }
  }

  int run() {
    if (const int rc = wait_for_vehicles(); rc != 0) return rc;
    batch_topic_.emplace(pp_, sd::batch_type(), sd::batch_topic(), sd::state_qos(o_.dds.clock()));
    writer_.emplace(pp_, *batch_topic_, sd::state_qos(o_.dds.clock()));
    sp::log("relaying %zu vehicles on %s (window %.2f ms)", ids_.size(), sd::batch_topic().c_str(), o_.window_ms);
    const std::int64_t last = sc_.steps();
    for (;;) {
      if (sp::stop_requested()) {
        report();
        return sp::kExitInterrupted;
      }
      const std::int64_t now = sd::wall_ns();
      const std::int64_t closes = gathering_.window_closes_ns();
      const std::int64_t wait_ns = std::clamp<std::int64_t>(closes == INT64_MAX ? 50'000'000 : closes - now, 0, 50'000'000);
      if (wait_ns > 0) ws_.wait(wait_ns);
      take();
      const std::int64_t t = sd::wall_ns();
      if (gathering_.due(t) && !publish(t)) return sp::kExitInterrupted;
      if (finished(t, last)) break;
    }
    if (gathering_.waiting() > 0 && !publish(sd::wall_ns())) return sp::kExitInterrupted;
    // Reliable batches (lockstep) still unacknowledged are delivered before the writer goes.
    dds_wait_for_acks(writer_->get(), DDS_SECS(5));
    report();
    return sp::kExitPass;
  }

 private:
  struct Source {
    int id;
    std::optional<sd::Topic> topic;
    std::optional<sd::Reader<skein_msg_VehicleState>> reader;
    std::int64_t last_step = -1;
    std::int64_t heard_ns = 0;
  };

  int wait_for_vehicles() {
    const std::int64_t start = sd::wall_ns(), deadline = start + static_cast<std::int64_t>(o_.presence_timeout_s * 1e9);
    std::int64_t said = start;
    for (;;) {
      if (sp::stop_requested()) return sp::kExitInterrupted;
      std::vector<int> missing;
      for (const auto& s : sources_)
        if (s->reader->matched() == 0) missing.push_back(s->id);
      if (missing.empty()) return 0;
      const std::int64_t now = sd::wall_ns();
      if (now > deadline || (!o_.quiet && now - said > 5'000'000'000)) {
        said = now;
        std::ostringstream m;
        for (std::size_t i = 0; i < missing.size() && i < 20; ++i) m << (i ? "," : "") << missing[i];
        if (missing.size() > 20) m << ",...";
        sp::log("%s %zu vehicle(s) to publish: [%s]", now > deadline ? "timed out waiting for" : "waiting for",
                missing.size(), m.str().c_str());
        if (now > deadline) return sp::kExitError;
      }
      usleep(10000);
    }
  }

  void take() {
    for (auto& s : sources_)
      s->reader->take([&](const skein_msg_VehicleState& w, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        const std::int64_t now = sd::wall_ns();
        std::string why = sd::from_wire(w, &scratch_);
        if (why.empty() && w.scenario_hash != sc_.hash) why = "another scenario";
        if (why.empty() && w.vehicle_id != s->id) why = "id differs from the topic's";
        if (!why.empty()) {
          // Never relayed: the receivers would reject it too, and a relay is not to spread it.
          ++rejected_[why.substr(0, why.find(':'))];
          return;
        }
        pending_.push_back(w);
        held_since_.push_back(now);
        s->last_step = std::max<std::int64_t>(s->last_step, w.step);
        s->heard_ns = now;
        gathering_.arrived(s->id, now);
      });
  }

  /// Sends what waits, in batches of at most kMaxPerBatch states.
  bool publish(std::int64_t now) {
    for (std::size_t first = 0; first < pending_.size(); first += kMaxPerBatch) {
      skein_msg_StateBatch b{};
      b.relay_id = o_.id;
      b.sequence_no = ++sequence_;
      b.source_time_ns = sd::wall_ns();
      b.states._length = static_cast<std::uint32_t>(std::min<std::size_t>(kMaxPerBatch, pending_.size() - first));
      b.states._maximum = b.states._length;
      b.states._buffer = pending_.data() + first;
      b.states._release = false;
      while (!writer_->write(b))
        if (sp::stop_requested()) return false;
      ++batches_;
    }
    for (std::int64_t t : held_since_)
      if (hold_us_.size() < 1000000) hold_us_.push_back(static_cast<float>(static_cast<double>(now - t) * 1e-3));
    relayed_ += static_cast<std::int64_t>(pending_.size());
    pending_.clear();
    held_since_.clear();
    gathering_.published(now);
    return true;
  }

  /// Every vehicle has sent its last step, or has been silent for --silent after one did.
  bool finished(std::int64_t now, std::int64_t last) const {
    bool any_done = false;
    for (const auto& s : sources_) any_done |= s->last_step >= last;
    if (!any_done) return false;
    const auto silent = static_cast<std::int64_t>(o_.silent_s * 1e9);
    return std::all_of(sources_.begin(), sources_.end(),
                       [&](const auto& s) { return s->last_step >= last || now - s->heard_ns > silent; });
  }

  void report() {
    std::string rejected;
    std::int64_t n_rejected = 0;
    for (const auto& [why, n] : rejected_) {
      rejected += (rejected.empty() ? "" : ", ") + why + " " + std::to_string(n);
      n_rejected += n;
    }
    sp::log("done: %" PRId64 " states relayed in %" PRId64 " batches (%.1f a batch; closed complete %" PRId64
            ", by the window %" PRId64 "); rejected %" PRId64 "%s%s%s; held p50 %.0f us, p99 %.0f us",
            relayed_, batches_, batches_ ? static_cast<double>(relayed_) / static_cast<double>(batches_) : 0.0,
            gathering_.closed_complete(), gathering_.closed_by_window(), n_rejected, rejected.empty() ? "" : " (",
            rejected.c_str(), rejected.empty() ? "" : ")", sd::TopicStats::percentile(hold_us_, 0.5),
            sd::TopicStats::percentile(hold_us_, 0.99));
    sp::log("resources: %s", sp::resources_text(static_cast<double>(sd::wall_ns() - started_ns_) * 1e-9).c_str());
  }

  const skein::Scenario& sc_;
  const Options& o_;
  std::vector<int> ids_;
  sd::Participant pp_;
  sd::WaitSet ws_;
  std::vector<std::unique_ptr<Source>> sources_;
  std::optional<sd::Topic> batch_topic_;
  std::optional<sd::Writer<skein_msg_StateBatch>> writer_;
  skein::Gathering gathering_;
  std::vector<skein_msg_VehicleState> pending_;  // the wire samples, unchanged
  std::vector<std::int64_t> held_since_;
  std::vector<float> hold_us_;
  skein::VehicleStateMsg scratch_;
  std::map<std::string, std::int64_t> rejected_;
  std::uint32_t sequence_ = 0;
  std::int64_t batches_ = 0, relayed_ = 0;
  const std::int64_t started_ns_ = sd::wall_ns();
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-relay: gathers the states of a swarm's vehicles from their own topics and publishes them\n"
               "together on skein_states, for agents started with --relay (docs/scale.md, \"The relay\").\n"
               "Exit status: 0 relayed to the end of the flight, 2 bad input, 3 runtime error, 130 stopped."};
  Options o;
  app.add_option("--scenario", o.scenario, "Scenario file (the swarm's)")->required();
  app.add_option("--vehicles", o.vehicles, "The vehicle ids it relays, comma-separated (default: every vehicle);\n"
                                           "one relay per host relays that host's vehicles")
      ->delimiter(',');
  app.add_option("--id", o.id, "This relay's id, the key of its batches (one per relay of a swarm)")
      ->check(CLI::Range(0, 9999))
      ->capture_default_str();
  app.add_option("--window-ms", o.window_ms, "The longest a state waits for the rest of its batch, ms\n"
                                             "(default: half the control period: a batch still reaches the\n"
                                             "agents before their next step)")
      ->check(sp::finite_in(0, 10000, true));
  app.add_option("--presence-timeout", o.presence_timeout_s, "Seconds to wait for every vehicle's writer at start-up")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_option("--silent", o.silent_s, "After a vehicle has flown its last step, seconds of silence after which\n"
                                         "another one counts as gone and the relay ends")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "No progress lines");
  sd::add_join_options(app, &o.dds, "Clock of the swarm: lockstep (reliable batches) or realtime (best effort)",
                      "Not offered: a relay republishes other vehicles' states, which DDS Security's\n"
                      "per-vehicle permissions grant no single process (docs/security.md)");
  if (const auto rc = sp::parse_command_line(app, argc, argv)) return *rc;
  sp::set_log_name("skein-relay " + std::to_string(o.id));
  if (!o.dds.security.empty()) {
    sp::log("error: --security: a relay republishes other vehicles' states, which the swarm's permissions "
            "grant no single process; fly a secure swarm without --relay");
    return sp::kExitBadInput;
  }
  const std::optional<skein::Scenario> loaded = skein::config::load_scenario_or_log(o.scenario);
  if (!loaded) return sp::kExitBadInput;
  const skein::Scenario& sc = *loaded;
  if (const std::string e = sd::relay_refusal(sc); !e.empty()) {
    sp::log("error: %s", e.c_str());
    return sp::kExitBadInput;
  }
  std::vector<int> ids = o.vehicles;
  if (ids.empty())
    for (const auto& v : sc.vehicles) ids.push_back(v.id);
  for (int id : ids)
    if (std::none_of(sc.vehicles.begin(), sc.vehicles.end(), [&](const auto& v) { return v.id == id; })) {
      sp::log("error: --vehicles: vehicle id %d is not in %s", id, o.scenario.c_str());
      return sp::kExitBadInput;
    }
  if (o.window_ms < 0) o.window_ms = sc.control_dt_s * 1e3 / 2.0;
  skein::GatherRule rule;
  rule.window_ns = static_cast<std::int64_t>(o.window_ms * 1e6);
  rule.live_ns = static_cast<std::int64_t>(10 * sc.control_dt_s * 1e9);  // wall: ten periods at speed 1
  try {
    skein::Gathering check(ids, rule);
  } catch (const std::invalid_argument& e) {
    sp::log("error: --vehicles: %s", e.what());
    return sp::kExitBadInput;
  }
  const std::optional<std::string> uri = sd::start(&o.dds, "relay", sc);
  if (!uri) return sp::kExitBadInput;
  sp::log("scenario %s (%016" PRIx64 "), DDS domain %d, config %s, %s mode", sc.name.c_str(), sc.hash, o.dds.domain,
          uri->c_str(), o.dds.mode.c_str());
  return sp::run_guarded([&] {
    Relay relay(sc, o, ids, rule);
    const int rc = relay.run();
    if (rc == sp::kExitInterrupted) sp::log("stopped by signal");
    return rc;
  });
}
