// skein-monitor: watches a distributed swarm. Subscribes to every vehicle's state and every
// formation reference; records, at the control rate, the same CSV and summary as
// `skein sim` (metrics from states alone), plus link.csv (age and step of each vehicle's
// latest sample) and message statistics; reports a vehicle that falls silent; exits by the
// scenario's pass criteria.
#include <unistd.h>

#include <cinttypes>
#include <condition_variable>
#include <deque>
#include <tuple>
#include <mutex>
#include <thread>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>

#include "skein/link/link_estimate.hpp"
#include "skein/process/process.hpp"
#include "skein/config/loader.hpp"
#include "skein/process/shell.hpp"
#include "skein/dds/outbox.hpp"
#include "skein/dds/rendezvous.hpp"
#include "skein/dds/sample_history.hpp"
#include "skein/dds/security.hpp"
#include "skein/dds/startup.hpp"
#include "skein/link/mcap.hpp"
#include "skein/monitor/flight_mcap.hpp"
#include "skein/monitor/metrics.hpp"
#include "skein_idl_text.hpp"
#include "live_page.hpp"
// Last: httplib.h pulls in <resolv.h>, whose `_res` macro would break Eigen's headers.
#include <httplib.h>

namespace fs = std::filesystem;
namespace sd = skein::dds;
namespace sp = skein::process;
namespace sa = skein;

namespace {

struct Options {
  std::string scenario;
  std::string out;
  sd::JoinOptions dds;  // --mode, --domain, --security
  double presence_timeout_s = 60.0;
  double silent_after_s = 0.5;
  double step_timeout_s = 10.0;
  bool quiet = false;
  bool force = false;
  bool resume = false;  // record a mission already under way (a restarted monitor)
  bool live = false;    // the redrawn live line even when stderr is not a terminal
  std::string http;     // the live view: HOST:PORT or PORT (host 127.0.0.1); empty: none
  std::string ready_file;  // made once joined (sp::ReadyFile)
  std::vector<int> intended_losses;  // killed on purpose (skein run --kill)
};

nlohmann::json stats_json(const sd::TopicStats& s) {
  using skein::monitor::json_value;
  const auto percentiles = [](const std::vector<float>& us) {
    return nlohmann::json{{"p50", json_value(sd::TopicStats::percentile(us, 0.5))},
                          {"p90", json_value(sd::TopicStats::percentile(us, 0.9))},
                          {"p99", json_value(sd::TopicStats::percentile(us, 0.99))},
                          {"max", json_value(sd::TopicStats::percentile(us, 1.0))}};
  };
  return {{"topic", s.topic},
          {"received", s.received},
          {"rejected", s.rejected},
          {"rejected_by_reason", s.rejected_by_reason},
          {"lost", s.lost},
          {"latency_us", percentiles(s.latency_us)},
          {"arrival_latency_us", percentiles(s.arrival_us)}};
}

/// The live view (--http): a loopback web server with the page (live_page.hpp), the newest
/// snapshot at /state and every new one at /events (server-sent events). The recording
/// thread only swaps a string under a mutex; the server's own threads do the rest.
class LiveView {
 public:
  LiveView(const std::string& host, int port) {
    srv_.Get("/", [this](const httplib::Request&, httplib::Response& r) {
      std::string page = skein::monitor_app::kLivePage;
      const std::string mark = "/*SNAPSHOT*/null", hmark = "/*HISTORY*/[]";
      std::lock_guard<std::mutex> lock(m_);
      if (!snapshot_.empty()) page.replace(page.find(mark), mark.size(), snapshot_);
      // The strip charts' last 60 s, so that a page loaded mid-flight starts filled.
      nlohmann::json h = nlohmann::json::array();
      for (const auto& [t, e, sep] : history_)
        h.push_back({t, e, skein::monitor::json_value(sep)});
      page.replace(page.find(hmark), hmark.size(), h.dump());
      r.set_content(page, "text/html; charset=utf-8");
    });
    srv_.Get("/state", [this](const httplib::Request&, httplib::Response& r) {
      std::lock_guard<std::mutex> lock(m_);
      r.set_content(snapshot_.empty() ? "{}" : snapshot_, "application/json");
    });
    srv_.Get("/events", [this](const httplib::Request&, httplib::Response& r) {
      r.set_header("Cache-Control", "no-cache");
      r.set_chunked_content_provider("text/event-stream", [this, seen = std::uint64_t{0}](size_t, httplib::DataSink& sink) mutable {
        std::unique_lock<std::mutex> lock(m_);
        cv_.wait_for(lock, std::chrono::seconds(1), [&] { return stopping_ || version_ != seen; });
        if (stopping_) {
          sink.done();
          return false;
        }
        if (version_ == seen) return sink.write(": idle\n\n", 9);  // a comment keeps the stream alive
        seen = version_;
        const std::string event = "data: " + snapshot_ + "\n\n";
        lock.unlock();
        return sink.write(event.data(), event.size());
      });
    });
    // Address reuse but not port sharing (httplib's default also sets SO_REUSEPORT, with
    // which a second monitor listened on the same port and the page showed either swarm).
    srv_.set_socket_options([](socket_t sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    listening_ = srv_.bind_to_port(host, port);
    if (listening_) thread_ = std::thread([this] { srv_.listen_after_bind(); });
  }
  /// False when the port could not be bound (in use): nothing is served.
  bool listening() const { return listening_; }
  ~LiveView() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stopping_ = true;
    }
    cv_.notify_all();
    srv_.stop();
    if (thread_.joinable()) thread_.join();
  }
  /// The newest snapshot, and the strip charts' point of it (flight time, worst formation
  /// error, closest pair), kept for the last 60 s of flight.
  void publish(double t_s, double max_formation_error_m, double min_separation_m, std::string json) {
    {
      std::lock_guard<std::mutex> lock(m_);
      snapshot_ = std::move(json);
      history_.emplace_back(t_s, max_formation_error_m, min_separation_m);
      while (!history_.empty() && std::get<0>(history_.front()) < t_s - 60.0) history_.pop_front();
      ++version_;
    }
    cv_.notify_all();
  }

 private:
  httplib::Server srv_;
  std::thread thread_;
  std::mutex m_;
  std::condition_variable cv_;
  std::string snapshot_;
  std::deque<std::tuple<double, double, double>> history_;
  std::uint64_t version_ = 0;
  bool stopping_ = false;
  bool listening_ = false;
};

class Monitor {
 public:
  Monitor(const sa::Scenario& sc, const Options& o, sd::ClockMode mode, std::ostream* csv, std::ostream* link,
          skein::mcap::Writer* mcap, LiveView* live)
      : live_(live),
        mcap_out_(mcap),
        sc_(sc),
        o_(o),
        mode_(mode),
        pp_(o.dds.domain, o.dds.credentials_or_null()),
        rv_(pp_, sd::Identity{true, -1, sc.hash, mode, false, sp::run_started_ns()}),
        ids_([&] {
          std::vector<int> v;
          for (const auto& s : sc.vehicles) v.push_back(s.id);
          std::sort(v.begin(), v.end());
          return v;
        }()),
        states_(pp_, ids_, mode, sc.hash, mode == sd::ClockMode::Lockstep ? 1u << 20 : 64u),
        refs_(pp_, sc.follower_ids(), mode, sc.hash, 4, !sc.controller.trajectory_references),  // statistics only
        ws_(pp_),
        recorder_(sc, csv, o.intended_losses),
        link_(link),
        tty_((isatty(STDERR_FILENO) || o.live) && !o.quiet) {
    if (sc.controller.trajectory_references) refs_.take_trajectories(pp_, mode, sa::ReferenceMaker(sc.schedule()));
    states_.attach(ws_);
    refs_.attach(ws_);
    states_.check_plausible(&plausibility_);
    refs_.check_plausible(&plausibility_);
    refs_.read_knots(sd::Knots{sc.controller.reference_knot_steps, sc.control_dt_s});
    const auto owner = [this](int id) { return rv_.owner(id); };
    states_.bind_writers(owner);
    refs_.bind_writers(owner);
    // The hop measured two ways (summary.json): to the take, and to the arrival.
    states_.time_arrivals();
    refs_.time_arrivals();
    if (link_) {
      *link_ << "t_s,step";
      for (int id : ids_) *link_ << ",v" << id << "_step,v" << id << "_age_s,v" << id << "_silent";
      *link_ << '\n';
    }
  }

  int run() {
    if (const int rc = rendezvous(); rc != 0) return rc;
    started_ = true;
    const int rc = record();
    if (tty_) std::fputc('\n', stderr);
    return rc;
  }

  /// The mission came and recording began (else the outputs hold only their headers).
  bool started() const { return started_; }

  /// flight.mcap's metadata, once the flight is over.
  void finish_recording(const std::string& scenario_text, const nlohmann::json& summary) {
    if (mcap_) mcap_->finish(scenario_text, summary);
  }

  skein::monitor::Summary summary() const {
    skein::monitor::Summary s = recorder_.finish();
    nlohmann::json silent = nlohmann::json::array();
    for (const Silence& x : silences_)
      silent.push_back({{"id", x.id}, {"last_step", x.last_step}, {"detected_after_s", skein::monitor::json_value(x.detected_after_s)}});
    s.link = {{"mode", sd::to_string(mode_)},
              {"resumed_from_step", resumed_from_},
              {"speed", skein::monitor::json_value(mission_.speed)},
              {"rows", recorder_.rows()},
              {"topics", {stats_json(states_.stats()), stats_json(refs_.stats())}},
              {"refused_commands", rv_.refused_commands()},
              {"silent", silent}};
    s.channel = skein::monitor::model_channel_json(sc_);
    return s;
  }

 private:
  struct Silence {
    int id;
    std::int64_t last_step;
    double detected_after_s;  // wall time from its last sample to the report
  };

  int rendezvous() {
    rv_.announce(false);
    if (const std::string e = ready_.mark(); !e.empty()) sp::log("warning: --ready-file: %s", e.c_str());
    bool ready = false;
    const std::int64_t deadline = sd::wall_ns() + static_cast<std::int64_t>(o_.presence_timeout_s * 1e9);
    sp::log("waiting for the swarm (%zu vehicles, %s mode)", ids_.size(), sd::to_string(mode_));
    for (;;) {
      if (sp::stop_requested()) return sp::kExitInterrupted;
      rv_.poll();  // a monitor is never refused; it ignores processes of other scenarios
      for (const auto& w : rv_.take_warnings()) sp::log("%s", w.c_str());
      if (!ready && states_.all_matched() && refs_.all_matched()) {
        ready = true;
        rv_.announce(true);
      }
      if (const auto m = rv_.mission()) {
        // A mission that started before this monitor did is another swarm's flight (or one
        // this monitor was not started for): recorded only when asked to (--resume).
        if (!o_.resume && m->start_epoch_ns < started_ns_) {
          sp::log("error: DDS domain %d is busy: a flight of this scenario has been under way since before this "
                  "monitor started (%s); choose another --domain, or pass --resume to record it",
                  o_.dds.domain, rv_.describe_peers().c_str());
          return sp::kExitBadInput;
        }
        mission_ = *m;
        sp::log("mission: step 0 at epoch %" PRId64 " ns, speed %.3g", m->start_epoch_ns, m->speed);
        return 0;
      }
      if (sd::wall_ns() > deadline) {
        std::string missing, left;
        const auto present = rv_.present_vehicles(), departed = rv_.departed_vehicles();
        for (int id : ids_) {
          std::string& list = departed.count(id) ? left : missing;
          if (!present.count(id)) list += (list.empty() ? "" : ",") + std::to_string(id);
        }
        sp::log("timed out after %.1f s waiting for the mission; missing vehicles [%s], left (their process ended) [%s]",
                o_.presence_timeout_s, missing.c_str(), left.c_str());
        return sp::kExitError;
      }
      usleep(10000);
    }
  }

  /// True once the leader has published the stop command (then the record ends).
  bool swarm_stopped() {
    rv_.poll();  // presence: who owns each id (a restarted vehicle); a monitor is never refused
    rv_.set_leader(recorder_.leader());
    rv_.mission();
    if (!rv_.stop_commanded()) return false;
    if (tty_) std::fputc('\n', stderr);
    sp::log("the leader stopped the swarm; writing what was recorded");
    return true;
  }

  /// Marks a vehicle silent when the monitor lacks its sample of step k and nothing has
  /// come from it for silent_after_s of wall time; back when it is heard again.
  void watch(std::int64_t k, std::int64_t now) {
    for (int id : ids_) {
      const auto* r = states_.latest(id);
      const bool behind = !r || r->msg.step < k;
      const std::int64_t since = r ? r->received_ns : mission_.start_epoch_ns;
      const double quiet_s = static_cast<double>(now - since) * 1e-9;
      // Lockstep has no wall-clock meaning: a vehicle slowed by a busy machine is not
      // silent until it has been quiet as long as the agents wait for a step. In real time
      // a slow link is not a silent one: the quiet is judged beyond the slowest link's
      // measured margin, and not before anything at all has come.
      const double limit_s = mode_ == sd::ClockMode::Lockstep ? std::max(o_.silent_after_s, o_.step_timeout_s)
                                                              : o_.silent_after_s + slowest_s_;
      if (behind && quiet_s > limit_s && now > mission_.start_epoch_ns && heard_any_ && !silent_.count(id)) {
        silent_.insert(id);
        silences_.push_back(Silence{id, r ? r->msg.step : -1, quiet_s});
        if (tty_) std::fputc('\n', stderr);
        sp::log("vehicle %d silent: no sample for %.2f s (last step %" PRId64 ")", id, quiet_s,
                r ? r->msg.step : -1);
      } else if (!behind && silent_.erase(id)) {
        sp::log("vehicle %d is back (step %" PRId64 ")", id, r->msg.step);
      }
    }
  }

  void add_row(std::int64_t k, bool exact) {
    std::vector<sa::VehicleStateMsg> row;
    const std::int64_t now = sd::wall_ns();
    // link.csv's row is composed whole and written with one flush, as timeseries.csv's:
    // a kill never leaves half a row.
    link_row_.clear();
    char cell[64];
    std::snprintf(cell, sizeof cell, "%.4f,%" PRId64, static_cast<double>(k) * sc_.control_dt_s, k);
    link_row_ += cell;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      const int id = ids_[i];
      const auto* r = exact ? states_.at(id, k) : states_.at_or_before(id, k);
      // Realtime: a vehicle whose step-k sample has not come is placed by dead reckoning
      // from its newest one (link.csv says which step was used), as long as a controller
      // would still use that sample (controller.state_timeout_s beyond its link's margin);
      // older, its row is left empty and not judged: a vehicle about to be called silent
      // is not a formation error.
      const double age_s = r ? static_cast<double>(k - r->msg.step) * sc_.control_dt_s : 0.0;
      const double usable_s = sc_.controller.state_timeout_s + (links_.empty() ? 0.0 : links_[i].tolerance_s());
      if (r && !silent_.count(id) && age_s <= usable_s + 1e-9) {
        row.push_back(r->msg);
        const auto behind = static_cast<double>(k - r->msg.step);
        if (behind > 0) {
          row.back().p_W += r->msg.v_W * (behind * sc_.control_dt_s);
          row.back().truth_p_W += r->msg.truth_v_W * (behind * sc_.control_dt_s);
        }
      }
      if (r)
        link_row_ += "," + std::to_string(r->msg.step) + "," +
                     skein::monitor::json_number(static_cast<double>(now - r->source_ns) * 1e-9);
      else
        link_row_ += ",,";
      link_row_ += silent_.count(id) ? ",1" : ",0";
    }
    link_row_ += '\n';
    if (link_) {
      link_->write(link_row_.data(), static_cast<std::streamsize>(link_row_.size()));
      link_->flush();
    }
    const skein::monitor::RowSummary rs = recorder_.add(k, row);
    if (mcap_) mcap_->row(k, row, rs, recorder_.judged());
    show(k, rs, row);
    if (live_) publish_live(k, rs, row, now);
  }

  /// The live view's snapshot, ten times a wall second at most (live_page.hpp reads it).
  void publish_live(std::int64_t k, const skein::monitor::RowSummary& rs, const std::vector<sa::VehicleStateMsg>& row,
                    std::int64_t now) {
    if (now - live_ns_ < 100'000'000 && k != sc_.steps()) return;
    live_ns_ = now;
    nlohmann::json vs = nlohmann::json::array();
    for (int id : ids_) {
      const auto* r = states_.latest(id);
      // The row's state, or (a silent vehicle, not in the row) the last one heard: drawn
      // where it was last, greyed.
      const sa::VehicleStateMsg* m = r ? &r->msg : nullptr;
      for (const sa::VehicleStateMsg& x : row)
        if (x.vehicle_id == id) m = &x;
      if (!m) continue;  // never heard
      nlohmann::json v = {{"id", id}, {"silent", silent_.count(id) > 0}};
      v["x"] = m->truth_p_W.x();
      v["y"] = m->truth_p_W.y();
      v["z"] = m->truth_p_W.z();
      v["yaw"] = m->euler_rad.z();
      // The tick points where it flies (its yaw is held; below walking speed, its yaw).
      const Eigen::Vector2d vel = m->truth_v_W.head<2>();
      v["heading"] = vel.norm() > 0.2 ? std::atan2(vel.y(), vel.x()) : m->euler_rad.z();
      v["mode"] = sa::to_string(m->mode);
      v["role"] = sa::to_string(m->role);
      v["term"] = m->term;
      v["avoiding"] = m->avoiding_id;
      if (m->has_slot && m->role == sa::Role::Follower) {
        const Eigen::Vector3d slot = m->truth_p_W - m->formation_error_m;
        v["slot"] = {slot.x(), slot.y()};
      }
      v["age_s"] = r ? skein::monitor::json_value(static_cast<double>(now - r->source_ns) * 1e-9) : nlohmann::json();
      // What the vehicle itself measured on its leader's link (followers; the leader: 0).
      v["link_latency_s"] = skein::monitor::json_value(m->link_latency_s);
      vs.push_back(v);
    }
    const std::int64_t last = sc_.steps();
    live_->publish(rs.t_s, rs.max_formation_error_m, rs.min_separation_m, nlohmann::json{{"scenario", sc_.name},
                                  {"t_s", rs.t_s},
                                  {"step", k},
                                  {"percent", last > 0 ? 100.0 * static_cast<double>(k) / static_cast<double>(last) : 100.0},
                                  {"min_separation_m", skein::monitor::json_value(rs.min_separation_m)},
                                  {"pair", {rs.pair[0], rs.pair[1]}},
                                  {"max_formation_error_m", rs.max_formation_error_m},
                                  {"safe_radius_m", sc_.avoidance.safe_radius_m},
                                  {"min_separation_limit_m", sc_.criteria.min_separation_m.value_or(0.0)},
                                  {"sent_bytes_per_vehicle_s", skein::monitor::json_value(sent_.bytes_per_vehicle_s)},
                                  {"vehicles", vs}}
                       .dump());
  }

  /// The live line: on a terminal (or with --live, when skein run shows it on its own) a
  /// line redrawn four times a second; otherwise a log line every 10 % of the flight. Each
  /// says the flight time, percentage, ETA, the worst formation error and closest pair
  /// since the last line, the vehicles not tracking now and those that were not at some
  /// step since the last line, and the silent ones.
  void show(std::int64_t k, const skein::monitor::RowSummary& rs, const std::vector<sa::VehicleStateMsg>& row) {
    const std::int64_t last = sc_.steps();
    const std::int64_t now = sd::wall_ns();
    sent_.update(o_.out, now);
    if (first_row_ns_ == 0) first_row_ns_ = now;
    worst_err_ = std::max(worst_err_, rs.max_formation_error_m);
    if (rs.min_separation_m < closest_) {
      closest_ = rs.min_separation_m;
      closest_pair_[0] = rs.pair[0];
      closest_pair_[1] = rs.pair[1];
    }
    for (const sa::VehicleStateMsg& m : row)
      if (m.mode != sa::Mode::Tracking) not_tracking_[m.vehicle_id] = m.mode;
    const bool due = tty_ ? now - shown_ns_ >= 250'000'000 || k == last
                          : !o_.quiet && (k % std::max<std::int64_t>(1, last / 10) == 0 || k == last);
    if (!due) return;
    shown_ns_ = now;
    const double done = last > 0 ? static_cast<double>(k) / static_cast<double>(last) : 1.0;
    const double elapsed_s = static_cast<double>(now - first_row_ns_) * 1e-9;
    // The ETA once 1 % is flown: before, there is nothing to estimate it from.
    char eta[32] = "ETA    - s";
    if (done > 0.01) std::snprintf(eta, sizeof eta, "ETA %4.0f s", elapsed_s * (1.0 - done) / done);
    std::string silent, modes, now_modes;
    for (int id : silent_) silent += (silent.empty() ? "" : ",") + std::to_string(id);
    for (const auto& [id, m] : not_tracking_) modes += (modes.empty() ? "" : " ") + std::to_string(id) + ":" + sa::to_string(m);
    for (const sa::VehicleStateMsg& m : row)
      if (m.mode != sa::Mode::Tracking)
        now_modes += (now_modes.empty() ? "" : " ") + std::to_string(m.vehicle_id) + ":" + sa::to_string(m.mode);
    char closest[48] = "-";
    if (std::isfinite(closest_))
      std::snprintf(closest, sizeof closest, "%.2f m (%d-%d)", closest_, closest_pair_[0], closest_pair_[1]);
    char sent[48] = "";
    if (std::isfinite(sent_.bytes_per_vehicle_s))
      std::snprintf(sent, sizeof sent, " | sent %.1f kB/vehicle-s", 1e-3 * sent_.bytes_per_vehicle_s);
    char line[576];
    std::snprintf(line, sizeof line,
                  "%s %5.1f%% t=%6.1f s %s | closest %s | worst form err %.3f m | not tracking now [%s], "
                  "since the last line [%s] | silent [%s]%s",
                  sc_.name.c_str(), 100.0 * done, rs.t_s, eta, closest, worst_err_, now_modes.c_str(), modes.c_str(),
                  silent.c_str(), sent);
    if (tty_) {
      std::fprintf(stderr, "\r%s\033[K", line);
      std::fflush(stderr);
    } else {
      sp::log("%s", line);
    }
    worst_err_ = 0.0;
    closest_ = std::numeric_limits<double>::infinity();
    closest_pair_[0] = closest_pair_[1] = -1;
    not_tracking_.clear();
  }

  static constexpr std::int64_t kMaxLagNs = 10'000'000'000;      // rows wait for a link at most this long
  static constexpr std::int64_t kStartGraceNs = 10'000'000'000;  // and for the first sample of all

  /// Real time: each vehicle's newest sample measures its link (link.hpp, in simulated
  /// seconds); slowest_s_ is the widest margin in wall seconds.
  void measure_links(std::int64_t period_ns) {
    double slowest = 0.0;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (const auto* r = states_.latest(ids_[i])) {
        heard_any_ = true;
        links_[i].observe(r->msg.step, (r->received_ns - mission_.start_epoch_ns) / period_ns, sc_.control_dt_s);
      }
      slowest = std::max(slowest, links_[i].tolerance_s());
    }
    slowest_s_ = slowest / mission_.speed;
  }

  /// flight.mcap: every accepted sample in the form it came off the wire, its times on
  /// the mission's clock.
  void start_recording() {
    if (!mcap_out_) return;
    mcap_.emplace(mcap_out_, sc_, skein::idl::kText, mission_.start_epoch_ns);
    states_.tap([this](const sd::StateHistory::Tapped& t) { mcap_->state(t.id, t.step, t.source_ns, t.cdr); });
    refs_.tap([this](const sd::RefHistory::Tapped& t) {
      if (t.trajectory)
        mcap_->trajectory(t.id, t.step, t.source_ns, t.cdr);
      else
        mcap_->reference(t.id, t.step, t.source_ns, t.cdr);
    });
  }

  int record() {
    const std::int64_t last = sc_.steps();
    links_.assign(ids_.size(), sa::LinkEstimate{});
    start_recording();
    if (mode_ == sd::ClockMode::Lockstep) {
      for (std::int64_t k = 0; k <= last; ++k) {
        std::int64_t waited_since = sd::wall_ns();
        for (;;) {
          states_.poll();
          refs_.poll();
          refs_.drop_before(std::numeric_limits<std::int64_t>::max());
          const std::int64_t now = sd::wall_ns();
          watch(k, now);
          bool complete = true;
          for (int id : ids_) complete = complete && (silent_.count(id) || states_.at(id, k));
          if (complete) break;
          if (sp::stop_requested() || (now - waited_since > 100'000'000 && swarm_stopped()))
            return sp::kExitInterrupted;
          if (silent_.size() == ids_.size() &&
              now - waited_since > static_cast<std::int64_t>(o_.step_timeout_s * 1e9)) {
            sp::log("every vehicle silent for %.1f s at step %" PRId64 "; stopping", o_.step_timeout_s, k);
            return sp::kExitError;
          }
          ws_.wait(DDS_MSECS(20));
        }
        add_row(k, true);
        states_.drop_before(k);
      }
      return 0;
    }
    const auto period_ns = static_cast<std::int64_t>(sc_.control_dt_s / mission_.speed * 1e9);
    // A row is due `lag` after its step: at least 3 periods, and the slowest link's
    // measured margin plus 2 periods (so a slow link's rows are made of its samples, not
    // dead reckoning from older ones), at most kMaxLag.
    const std::int64_t base_lag_ns = std::max<std::int64_t>(3 * period_ns, 10'000'000);
    auto lag = [&] {
      return std::min(kMaxLagNs, std::max(base_lag_ns, static_cast<std::int64_t>(slowest_s_ * 1e9) + 2 * period_ns));
    };
    const std::int64_t lag_ns = lag();
    const std::int64_t check_every = std::max<std::int64_t>(1, 200'000'000 / std::max<std::int64_t>(1, period_ns));
    // A monitor started after the mission (a restart): the steps already flown are a gap,
    // recorded as empty rows, not judged, and nobody is reported silent for them.
    resumed_from_ = std::max<std::int64_t>(0, (sd::wall_ns() - mission_.start_epoch_ns - lag_ns) / period_ns);
    if (resumed_from_ > 0) sp::log("the mission is under way: recording from step %" PRId64 " (the steps before are a gap)", resumed_from_);
    for (std::int64_t k = 0; k < std::min(resumed_from_, last + 1); ++k) recorder_.add(k, {});
    for (std::int64_t k = resumed_from_; k <= last; ++k) {
      // Take samples as they arrive (so latencies are true) until the row is due; before
      // anything has come at all (a slow wire at the start), for up to kStartGraceNs more.
      // The due time follows what is measured meanwhile.
      auto due = [&] { return mission_.start_epoch_ns + k * period_ns + lag() + (heard_any_ ? 0 : kStartGraceNs); };
      // The step the flight is at by the wall clock (this monitor's rows lag it).
      const std::int64_t flying = std::max<std::int64_t>(0, (sd::wall_ns() - mission_.start_epoch_ns) / period_ns);
      states_.set_now_step(flying);
      refs_.set_now_step(flying);
      for (std::int64_t now = sd::wall_ns(); now < due(); now = sd::wall_ns()) {
        if (sp::stop_requested()) return sp::kExitInterrupted;
        ws_.wait(std::min<std::int64_t>(due() - now, DDS_MSECS(50)));
        states_.poll();
        refs_.poll();
        refs_.drop_before(std::numeric_limits<std::int64_t>::max());
        measure_links(period_ns);
      }
      if (sp::stop_requested() || (k % check_every == 0 && swarm_stopped())) return sp::kExitInterrupted;
      states_.poll();
      watch(k, sd::wall_ns());
      add_row(k, false);
    }
    return 0;
  }

  LiveView* live_;
  skein::mcap::Writer* mcap_out_;
  std::optional<skein::monitor::FlightMcap> mcap_;
  std::int64_t live_ns_ = 0;
  const sa::Scenario& sc_;
  const sa::Plausibility plausibility_ = sa::Plausibility::of(sc_);
  Options o_;
  sp::ReadyFile ready_{o_.ready_file};
  sd::ClockMode mode_;
  sd::Participant pp_;
  sd::Rendezvous rv_;
  std::vector<int> ids_;
  sd::StateHistory states_;
  sd::RefHistory refs_;
  sd::WaitSet ws_;
  skein::monitor::FlightRecorder recorder_;
  std::ostream* link_;
  bool tty_;
  sd::Mission mission_;
  std::int64_t resumed_from_ = 0;
  std::set<int> silent_;
  std::vector<sa::LinkEstimate> links_;  // real time: by index of ids_
  double slowest_s_ = 0.0;               // the widest margin measured, wall s
  bool heard_any_ = false;               // any vehicle's sample has come
  bool started_ = false;
  std::vector<Silence> silences_;
  std::int64_t shown_ns_ = 0;
  std::string link_row_;
  std::int64_t started_ns_ = sd::wall_ns();
  // The live line's accumulators since its last update.
  std::int64_t first_row_ns_ = 0;
  /// What the vehicles sent per vehicle-second lately, from their traffic files in the run
  /// folder (the agents' --out; skein run's): read once a wall second, the rate between two
  /// reads. NaN until then, and where the vehicles write elsewhere (other hosts).
  struct SentRate {
    double bytes_per_vehicle_s = std::numeric_limits<double>::quiet_NaN();
    std::int64_t read_ns = 0;
    double bytes = 0.0, vehicle_s = 0.0;
    void update(const std::string& run_folder, std::int64_t now) {
      if (now - read_ns < 1'000'000'000) return;
      read_ns = now;
      const nlohmann::json t = skein::monitor::read_traffic(run_folder);
      if (t.is_null()) return;
      double b = 0.0, s = 0.0;
      for (const auto& v : t["vehicles"]) {
        for (const auto& [kind, k] : v["topics"].items()) b += k.value("bytes", 0.0);
        s += v.value("seconds", 0.0);
      }
      if (vehicle_s > 0.0 && s < vehicle_s + 0.5) return;  // the files moved on too little
      if (vehicle_s > 0.0) bytes_per_vehicle_s = (b - bytes) / (s - vehicle_s);
      bytes = b;
      vehicle_s = s;
    }
  };
  SentRate sent_;
  double worst_err_ = 0.0, closest_ = std::numeric_limits<double>::infinity();
  int closest_pair_[2] = {-1, -1};
  std::map<int, sa::Mode> not_tracking_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-monitor: records a distributed skein swarm (CSV, summary.json, link statistics)\n"
               "and judges it by the scenario's pass criteria.\n"
               "Exit status: 0 pass, 1 a criterion failed, 2 bad input, 3 runtime error, 130 stopped\n"
               "(outputs are written in every case that got as far as the start)."};
  Options o;
  app.add_option("--scenario", o.scenario, "Scenario file (the one the agents fly)")->required();
  app.add_option("--out", o.out, "Output folder (default runs/<scenario name>)");
  sd::add_join_options(app, &o.dds, "Clock of the swarm: lockstep or realtime",
                      "Join with DDS Security: the key folder of `skein keys` (identity monitor)");
  app.add_option("--presence-timeout", o.presence_timeout_s, "Seconds to wait for the mission to start")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_option("--silent-after", o.silent_after_s, "Wall seconds without a sample before a vehicle is reported silent\n(lockstep: at least --step-timeout)")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout_s, "Lockstep: seconds with every vehicle silent before giving up")
      ->check(sp::finite_in(0, 3600, true))
      ->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "No progress display");
  app.add_option("--http", o.http, "Serve the live view (top view, strip charts, vehicles) at HOST:PORT, or PORT on\n"
                                   "127.0.0.1 (loopback unless a host is named)");
  app.add_flag("--live", o.live, "The redrawn live line even when stderr is not a terminal (skein run on a terminal)");
  app.add_flag("--force", o.force, "Overwrite the outputs of a previous run in --out");
  app.add_option("--intended-losses", o.intended_losses,
                 "Vehicles killed on purpose (skein run --kill): their loss is reported, not counted\n"
                 "against criteria.max_vehicles_lost")
      ->delimiter(',');
  app.add_option("--ready-file", o.ready_file, "Made once this monitor has joined the swarm (its DDS endpoints exist and its\n"
                                               "presence is announced), removed at exit: a container's healthcheck");
  bool no_mcap = false;
  app.add_flag("--no-mcap", no_mcap, "Write no flight.mcap (the recording for Foxglove, Lichtblick, PlotJuggler)");
  std::string mcap_compression = "zstd";
  app.add_option("--mcap-compression", mcap_compression, "flight.mcap's chunks: zstd, lz4 or none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))
      ->capture_default_str();
  app.add_flag("--resume", o.resume, "Record a flight already under way (a restarted monitor); without it a\n"
                                     "mission that started before this monitor is refused as a busy domain");
  if (const auto rc = sp::parse_command_line(app, argc, argv)) return *rc;

  sp::set_log_name("skein-monitor");
  const std::optional<sa::Scenario> loaded = skein::config::load_scenario_or_log(o.scenario);
  if (!loaded) return sp::kExitBadInput;
  const sa::Scenario& sc = *loaded;
  const std::optional<std::string> uri = sd::start(&o.dds, "monitor", sc);
  if (!uri) return sp::kExitBadInput;
  if (o.out.empty()) o.out = "runs/" + sc.name;
  std::error_code ec;
  if (!o.force && fs::exists(fs::path(o.out) / "timeseries.csv", ec)) {
    sp::log("error: %s already holds a run's timeseries.csv: pass --force to overwrite it, or choose another --out",
            o.out.c_str());
    return sp::kExitBadInput;
  }
  fs::create_directories(o.out, ec);
  std::ofstream csv(fs::path(o.out) / "timeseries.csv", std::ios::binary);
  std::ofstream link(fs::path(o.out) / "link.csv", std::ios::binary);
  std::optional<skein::mcap::Writer> mcap;
  try {
    if (!no_mcap)
      mcap.emplace((fs::path(o.out) / "flight.mcap").string(), "skein", std::size_t{1} << 20,
                   skein::mcap::parse_compression(mcap_compression));
  } catch (const std::exception& e) {
    sp::log("error: %s", e.what());
    return sp::kExitError;
  }
  if (ec || !csv || !link) {
    sp::log("error: cannot write into %s", o.out.c_str());
    return sp::kExitError;
  }
  sp::log("scenario %s (%016" PRIx64 "), DDS domain %d, config %s, output %s, %s", sc.name.c_str(), sc.hash,
          o.dds.domain, uri->c_str(), o.out.c_str(), o.dds.security_text().c_str());
  // Stopped before recording: it leaves nothing behind (the files hold only their headers).
  auto discard_outputs = [&] {
    csv.close();
    link.close();
    mcap.reset();
    fs::remove(fs::path(o.out) / "timeseries.csv", ec);
    fs::remove(fs::path(o.out) / "link.csv", ec);
    fs::remove(fs::path(o.out) / "flight.mcap", ec);
  };
  return sp::run_guarded([&] {
    std::optional<LiveView> live;
    if (!o.http.empty()) {
      const auto colon = o.http.rfind(':');
      const std::string host = colon == std::string::npos ? "127.0.0.1" : o.http.substr(0, colon);
      const std::string port_text = colon == std::string::npos ? o.http : o.http.substr(colon + 1);
      char* end = nullptr;
      const long port = std::strtol(port_text.c_str(), &end, 10);
      if (port_text.empty() || *end || port < 1 || port > 65535) {
        sp::log("error: --http: expected HOST:PORT or PORT (1-65535), got '%s'", o.http.c_str());
        return sp::kExitBadInput;
      }
      live.emplace(host, static_cast<int>(port));
      if (!live->listening()) {  // refused before recording: it leaves nothing behind
        sp::log("error: --http: cannot listen on %s:%ld: the port is in use (another monitor's live view?); choose "
                "another --http port", host.c_str(), port);
        discard_outputs();
        return sp::kExitBadInput;
      }
      sp::log("live view: http://%s:%ld/", host.c_str(), port);
    }
    Monitor m(sc, o, o.dds.clock(), &csv, &link, mcap ? &*mcap : nullptr, live ? &*live : nullptr);
    const int rc = m.run();
    if (rc != 0 && !m.started()) discard_outputs();  // refused, or timed out, before recording
    if (rc != 0 && rc != sp::kExitInterrupted) return rc;
    skein::monitor::Summary s = m.summary();
    s.run = sp::provenance("skein-monitor", argc, argv);
    s.run["mode"] = o.dds.mode;
    s.run["speed"] = s.link.value("speed", nlohmann::json());
    if (rc == sp::kExitInterrupted) {
      s.outcome = "stopped";
      s.pass = false;
    }
    const nlohmann::json summary_json = s.to_json();
    std::ofstream summary(fs::path(o.out) / "summary.json"), text(fs::path(o.out) / "summary.txt");
    summary << summary_json.dump(2) << '\n';
    text << s.to_text();
    for (std::ostream* os : {static_cast<std::ostream*>(&csv), static_cast<std::ostream*>(&link),
                             static_cast<std::ostream*>(&summary), static_cast<std::ostream*>(&text)})
      os->flush();
    bool recorded = true;
    if (mcap) {
      try {
        m.finish_recording(sp::read_text(o.scenario), summary_json);
        mcap->close();
      } catch (const std::exception& e) {
        sp::log("error: %s", e.what());
        recorded = false;
      }
    }
    if (!csv || !link || !summary || !text || !recorded) {
      sp::log("error: writing the outputs into %s failed (disk full?)", o.out.c_str());
      return sp::kExitError;
    }
    std::fputs(s.to_text().c_str(), stdout);
    std::printf("outputs: %s/{timeseries.csv,link.csv,summary.json%s}\n", o.out.c_str(), mcap ? ",flight.mcap" : "");
    if (rc == sp::kExitInterrupted) {
      sp::log("stopped by signal; outputs hold the flight so far");
      return rc;
    }
    return s.pass ? sp::kExitPass : sp::kExitFail;
  });
}
