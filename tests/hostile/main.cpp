// skein-hostile: a stranger on the swarm's domain, written against the project's own IDL
// (the tests' adversary, never installed). With the scenario's hash it sends, during a
// flight:
//   - a stop command claiming to come from the leader (vehicle 0);
//   - a Presence claiming vehicle 2 with an earlier start time (an eviction attempt);
//   - a state for vehicle 1 with a step far in the future;
// each --repeat times, --every-ms apart. docs/security.md says what each must meet.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include <CLI/CLI.hpp>

#include "skein/config/loader.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"
#include "skein.h"

namespace sd = skein::dds;

int main(int argc, char** argv) {
  CLI::App app{"skein-hostile: forged stop, Presence and far-future state on a swarm's domain (for tests)"};
  std::string scenario;
  int domain = 0, repeat = 5, every_ms = 200;
  app.add_option("--scenario", scenario, "The swarm's scenario file (for its hash)")->required();
  app.add_option("--domain", domain, "The swarm's DDS domain")->required();
  app.add_option("--repeat", repeat, "Rounds of forgeries")->capture_default_str();
  app.add_option("--every-ms", every_ms, "Milliseconds between rounds")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const skein::agent::Scenario sc = skein::config::load_scenario(scenario);
  sd::Participant pp(domain);
  sd::Topic mission(pp, &skein_msg_MissionCommand_desc, "skein_mission", sd::control_qos());
  sd::Topic presence(pp, &skein_msg_Presence_desc, "skein_presence", sd::control_qos());
  sd::Topic state(pp, &skein_msg_VehicleState_desc, sd::state_topic(1), sd::state_qos(sd::ClockMode::Realtime));
  sd::Writer<skein_msg_MissionCommand> mw(pp, mission, sd::control_qos());
  sd::Writer<skein_msg_Presence> pw(pp, presence, sd::control_qos());
  sd::Writer<skein_msg_VehicleState> sw(pp, state, sd::state_qos(sd::ClockMode::Realtime));
  usleep(1000000);  // discovery
  for (int r = 0; r < repeat; ++r) {
    skein_msg_MissionCommand stop{};
    stop.origin_id = 0;
    stop.scenario_hash = sc.hash;
    stop.clock_mode = 1;
    stop.speed = 1.0;
    stop.stop = true;
    mw.write(stop);
    skein_msg_Presence p{};
    p.token = 0x5eed0000u + static_cast<unsigned>(r);
    p.kind = 0;
    p.vehicle_id = 2;
    p.pid = 1;
    std::strcpy(p.host, "stranger");
    p.started_ns = 1;  // "earlier" than anyone
    p.scenario_hash = sc.hash;
    p.clock_mode = 1;
    p.ready = true;
    pw.write(p);
    skein::agent::VehicleStateMsg m;
    m.vehicle_id = 1;
    m.step = 1000000000000LL;
    m.role = skein::agent::Role::Follower;
    m.p_W = m.truth_p_W = Eigen::Vector3d(0, 0, 10);
    m.term = 1;
    skein_msg_VehicleState w{};
    sd::to_wire(m, sd::WireStamp{sc.hash, sd::wall_ns()}, &w);
    sw.write(w);
    usleep(static_cast<useconds_t>(every_ms) * 1000);
  }
  std::printf("skein-hostile: %d rounds sent\n", repeat);
  return 0;
}
