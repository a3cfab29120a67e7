#include "skein/sim/sim.hpp"

#include <memory>

#include "skein/link/bus.hpp"
#include "skein/sim/workers.hpp"
#include "skein/vehicle/vehicle.hpp"

namespace skein::sim {

monitor::Summary run(const skein::Scenario& sc, std::ostream* csv, const Progress& progress, const Observer& observer,
                     int threads) {
  auto cache = std::make_shared<const skein::FormationController>(sc);
  std::vector<skein::Vehicle> vehicles;
  vehicles.reserve(sc.vehicles.size());
  const auto field = skein::turbulence_field(sc);  // one frozen field for the flight, shared
  for (const auto& spec : sc.vehicles) vehicles.emplace_back(sc, spec.id, cache, field);
  skein::Network network(sc.network, sc.control_dt_s);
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
  std::vector<skein::FormationRefMsg> sent;          // this step's, for the observer
  std::vector<skein::LeaderTrajectoryMsg> trajectories;
  // Each vehicle's inbox is read from the samples committed at the last step, and what it
  // publishes is committed in vehicle order after all have stepped: the lockstep rule
  // (bus.hpp), so the vehicles step in parallel and the result is the same at any count.
  auto inbox = [&](size_t i) {
    skein::Vehicle& v = vehicles[i];
    v.interest(&interests[i]);
    bus.inbox_for(v.id(), v.controller_state().view.leader, &interests[i], &inboxes[i]);
  };
  for (std::int64_t k = 0; k <= last; ++k) {
    sent.clear();
    trajectories.clear();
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
          if (observer) sent.push_back(r);
        }
      } else if (const skein::LeaderTrajectoryMsg* tr = v.trajectory()) {
        for (const auto& spec : sc.vehicles)
          if (maker.make(*tr, spec.id, &made)) bus.publish(made);
        if (observer) trajectories.push_back(*tr);
      }
    }
    bus.commit();
    const std::vector<skein::VehicleStateMsg> states = bus.states();
    const monitor::RowSummary rs = recorder.add(k, states);
    if (observer) observer(StepRecord{k, states, sent, trajectories, rs, recorder.judged()});
    if (k < last)
      workers.run(vehicles.size(), [&](size_t i) {
        if (!lost[i]) vehicles[i].advance();
      });
    if (progress && (k % every == 0 || k == last)) progress(k, last);
  }
  return recorder.finish();
}

}  // namespace skein::sim
