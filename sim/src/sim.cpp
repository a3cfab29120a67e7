#include "skein/sim/sim.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "skein/link/bus.hpp"
#include "skein/sim/workers.hpp"
#include "skein/vehicle/vehicle.hpp"

namespace skein::sim {

namespace {

/// What the recorder is handed of one step.
struct Step {
  std::int64_t k = 0;
  std::vector<skein::VehicleStateMsg> states;
  std::vector<skein::FormationRefMsg> sent;
  std::vector<skein::LeaderTrajectoryMsg> trajectories;
};

/// The recorder (and the observer) on a thread of their own, judging and writing step k
/// while the vehicles fly step k + 1: it reads only what it is handed, in step order, so
/// its rows are the same bytes. Inline (no thread) when `threaded` is false.
class Recording {
 public:
  Recording(monitor::FlightRecorder* recorder, const Observer* observer, bool threaded)
      : recorder_(recorder), observer_(observer) {
    if (threaded) thread_ = std::thread([this] { serve(); });
  }
  ~Recording() { stop(); }
  void push(Step step) {
    if (!thread_.joinable()) return record(step);
    std::unique_lock<std::mutex> lock(m_);
    room_.wait(lock, [&] { return queue_.size() < kDepth || error_; });
    if (error_) std::rethrow_exception(error_);
    queue_.push_back(std::move(step));
    ready_.notify_one();
  }
  /// Waits for every step handed over; rethrows what the recorder threw.
  void finish() {
    stop();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  static constexpr std::size_t kDepth = 2;  // steps waiting at most: memory stays bounded
  void record(const Step& s) {
    const monitor::RowSummary rs = recorder_->add(s.k, s.states);
    if (*observer_) (*observer_)(StepRecord{s.k, s.states, s.sent, s.trajectories, rs, recorder_->judged()});
  }
  void serve() {
    for (;;) {
      Step s;
      {
        std::unique_lock<std::mutex> lock(m_);
        ready_.wait(lock, [&] { return !queue_.empty() || done_; });
        if (queue_.empty()) return;
        s = std::move(queue_.front());
        queue_.pop_front();
        room_.notify_one();
      }
      try {
        record(s);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m_);
        error_ = std::current_exception();
        queue_.clear();
        room_.notify_one();
        return;
      }
    }
  }
  void stop() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(m_);
      done_ = true;
    }
    ready_.notify_one();
    thread_.join();
  }
  monitor::FlightRecorder* recorder_;
  const Observer* observer_;
  std::thread thread_;
  std::mutex m_;
  std::condition_variable ready_, room_;
  std::deque<Step> queue_;
  bool done_ = false;
  std::exception_ptr error_;
};

}  // namespace

monitor::Summary run(const skein::Scenario& sc, std::ostream* csv, const Progress& progress, const Observer& observer,
                     int threads, const std::function<bool()>& stop) {
  auto cache = std::make_shared<const skein::FormationController>(sc);
  std::vector<skein::Vehicle> vehicles;
  vehicles.reserve(sc.vehicles.size());
  const auto field = skein::turbulence_field(sc);  // one frozen field for the flight, shared
  for (const auto& spec : sc.vehicles) vehicles.emplace_back(sc, spec.id, cache, field);
  skein::Network network(sc.network, sc.control_dt_s, sc.traffic(true));
  skein::InMemoryBus bus(&network, sc.network_retention_steps(), sc.listen_radius_m());
  monitor::FlightRecorder recorder(sc, csv);
  Workers workers(std::max(1, std::min<int>(threads, static_cast<int>(vehicles.size()))));
  const std::int64_t last = sc.steps();
  const std::int64_t every = std::max<std::int64_t>(1, last / 20);
  std::vector<bool> lost(vehicles.size(), false);
  std::vector<skein::Interest> interests(vehicles.size());
  std::vector<skein::Inbox> inboxes(vehicles.size());
  // reference_mode trajectory: each follower makes its reference from the leader's
  // trajectory on reception, as skein-agent does; the bus carries the result on the same
  // leader -> follower link, so the network model treats both modes alike.
  skein::ReferenceMaker maker(sc.schedule());
  skein::FormationRefMsg made;
  Recording recording(&recorder, &observer, workers.threads() > 1);
  // Each vehicle's inbox is read from the samples committed at the last step, and what it
  // publishes is committed in vehicle order after all have stepped: the lockstep rule
  // (bus.hpp), so the vehicles step in parallel and the result is the same at any count.
  auto inbox = [&](size_t i) {
    skein::Vehicle& v = vehicles[i];
    v.interest(&interests[i]);
    bus.inbox_for(v.id(), v.controller_state().view.leader, &interests[i], &inboxes[i]);
  };
  for (std::int64_t k = 0; k <= last; ++k) {
    Step step;
    step.k = k;
    const double t = static_cast<double>(k) * sc.control_dt_s;
    for (size_t i = 0; i < vehicles.size(); ++i)
      for (const skein::FaultEvent& f : sc.faults)
        if (!lost[i] && f.vehicle == vehicles[i].id() && t >= f.t_s - 1e-9) {
          lost[i] = true;  // its process is gone: it neither flies nor publishes again
          bus.remove(f.vehicle);
        }
    if (!bus.concurrent_reads())  // the network model's memo is written as it is read
      for (size_t i = 0; i < vehicles.size(); ++i)
        if (!lost[i]) inbox(i);
    workers.run(vehicles.size(), [&](size_t i) {
      if (lost[i]) return;
      if (bus.concurrent_reads()) inbox(i);
      vehicles[i].control(k, inboxes[i]);
    });
    for (size_t i = 0; i < vehicles.size(); ++i) {
      if (lost[i]) continue;
      skein::Vehicle& v = vehicles[i];
      bus.publish(v.last_state());
      if (!sc.controller.trajectory_references) {
        for (const auto& r : v.references()) {
          bus.publish(r);
          if (observer) step.sent.push_back(r);
        }
      } else if (const skein::LeaderTrajectoryMsg* tr = v.trajectory()) {
        for (const auto& spec : sc.vehicles)
          if (maker.make(*tr, spec.id, &made)) bus.publish(made);
        if (observer) step.trajectories.push_back(*tr);
      }
    }
    bus.commit();
    step.states = bus.states();
    recording.push(std::move(step));
    if (stop && stop()) break;
    if (k < last)
      workers.run(vehicles.size(), [&](size_t i) {
        if (!lost[i]) vehicles[i].advance();
      });
    if (progress && (k % every == 0 || k == last)) progress(k, last);
  }
  recording.finish();
  monitor::Summary s = recorder.finish();
  if (const skein::ChannelCounts* c = network.channel_counts(last)) s.channel = monitor::channel_json(sc, *c);
  return s;
}

}  // namespace skein::sim
