// bench_leader_bytes: what the leader publishes per step in each reference mode, for
// scenario files of any size (bench/swarm_bench.sh makes them with make_swarm.py). The
// leader's first control step gives its references and its trajectory; each is written
// through Cyclone on this process's own participant and taken back serialized
// (dds_takecdr), so the sizes are Cyclone's own, not a formula: the payload of each DATA
// submessage (RTPS and UDP headers not included).
//
// usage: bench_leader_bytes --domain D SCENARIO...
// prints: scenario, vehicles, then per mode: samples per step, bytes per step, bytes per s.
#include <unistd.h>

#include <cinttypes>
#include <cstdio>

#include <CLI/CLI.hpp>
#include <dds/ddsi/ddsi_serdata.h>

#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"

namespace sd = skein::dds;
namespace sa = skein;

namespace {

/// The serialized size of one sample of T written on topic `name`.
template <class T>
std::uint32_t serialized_size(const sd::Participant& pp, const dds_topic_descriptor_t* desc, const std::string& name,
                              const T& sample) {
  const sd::Qos q = sd::Qos().reliable().keep_all();
  sd::Topic t(pp, desc, name, q);
  sd::Writer<T> w(pp, t, q);
  sd::Entity r(dds_create_reader(pp.get(), t.get(), q.get(), nullptr), "dds_create_reader");
  w.write(sample);
  ddsi_serdata* d[1] = {nullptr};
  dds_sample_info_t info;
  for (int tries = 0; tries < 1000; ++tries) {
    const dds_return_t n = dds_takecdr(r.get(), d, 1, &info, DDS_ANY_STATE);
    if (n == 1) {
      const std::uint32_t size = ddsi_serdata_size(d[0]);
      ddsi_serdata_unref(d[0]);
      return size;
    }
    usleep(1000);
  }
  throw std::runtime_error("bench_leader_bytes: the sample did not come back on " + name);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_leader_bytes: the leader's bytes per step in both reference modes (Cyclone's own serialization)"};
  int domain = 0;
  std::vector<std::string> files;
  app.add_option("--domain", domain, "A DDS domain of this run's slot (scripts/slot.sh)")->required();
  app.add_option("SCENARIO", files, "Scenario files")->required();
  CLI11_PARSE(app, argc, argv);
  sd::Participant pp(domain);
  std::printf("scenario,vehicles,control_hz,per_follower_samples,per_follower_bytes_per_step,per_follower_bytes_per_s,"
              "trajectory_samples,trajectory_bytes_per_step,trajectory_bytes_per_s\n");
  int topic = 0;
  for (const std::string& f : files) {
    const sa::Scenario sc = skein::config::load_scenario(f);
    int leader = sc.vehicles.front().id;
    for (const auto& v : sc.vehicles)
      if (v.role == sa::Role::Leader) leader = v.id;
    sa::Vehicle v(sc, leader);
    v.control(0, sa::Inbox{});
    const sd::WireStamp stamp{sc.hash, sd::wall_ns()};
    std::uint64_t per_follower = 0;
    const auto horizon = static_cast<std::uint32_t>(sc.controller.horizon_steps + 1);
    for (const auto& r : v.references()) {
      sd::WireReference w(horizon);
      sd::to_wire(r, stamp, w.get());
      per_follower += serialized_size(pp, &skein_msg_FormationReference_desc, "bench_ref_" + std::to_string(topic++), *w.get());
    }
    sd::WireTrajectory tw(horizon, static_cast<std::uint32_t>(sc.vehicles.size()));
    sd::to_wire(*v.trajectory(), stamp, tw.get());
    const std::uint64_t traj =
        serialized_size(pp, &skein_msg_LeaderTrajectory_desc, "bench_traj_" + std::to_string(topic++), *tw.get());
    const double hz = 1.0 / sc.control_dt_s;
    std::printf("%s,%zu,%.0f,%zu,%" PRIu64 ",%.0f,1,%" PRIu64 ",%.0f\n", sc.name.c_str(), sc.vehicles.size(), hz,
                v.references().size(), per_follower, static_cast<double>(per_follower) * hz, traj,
                static_cast<double>(traj) * hz);
  }
  return 0;
}
