// skein-hostile: a stranger on the swarm's domain, written against the project's own IDL
// (the tests' adversary, never installed). With the scenario's hash it sends, during a
// flight, each --repeat times, --every-ms apart:
//   - a stop command claiming to come from the leader (vehicle 0);
//   - a Presence claiming vehicle 2 with an earlier start time (an eviction attempt);
//   - a state for vehicle 1 with a step far in the future;
//   - a copy of vehicle 1's newest real state, 3 m off, one step ahead (plausible);
//   - a reference for follower 1 that copies follower 2's newest horizon, one step ahead;
// With --security DIR --as NAME it joins with that identity's credentials (a credentialed
// member) and also tries to publish a reference for follower 1 and a stop, which access
// control must deny. At the end it prints one JSON line: what it matched, read and sent.
// docs/security.md says what each forgery must meet.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "skein/config/loader.hpp"
#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"
#include "skein/dds/security.hpp"
#include "skein.h"

namespace sd = skein::dds;

namespace {

/// An entity the stranger tries to create: the entity, or the refusal (e.g. by access control).
template <class T, class... A>
std::optional<T> attempt(nlohmann::json& log, const std::string& what, A&&... a) {
  try {
    std::optional<T> t;
    t.emplace(std::forward<A>(a)...);
    log["allowed"].push_back(what);
    return t;
  } catch (const sd::DdsError& e) {
    log["denied"].push_back(what + ": " + e.what());
    return std::nullopt;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skein-hostile: forged stop, Presence, states and references on a swarm's domain (for tests)"};
  std::string scenario, security, as;
  int domain = 0, repeat = 5, every_ms = 200;
  app.add_option("--scenario", scenario, "The swarm's scenario file (for its hash)")->required();
  app.add_option("--domain", domain, "The swarm's DDS domain")->required();
  app.add_option("--repeat", repeat, "Rounds of forgeries")->capture_default_str();
  app.add_option("--every-ms", every_ms, "Milliseconds between rounds")->capture_default_str();
  app.add_option("--security", security, "Join with DDS Security from this key folder (a credentialed member)");
  app.add_option("--as", as, "The identity to join as (e.g. vehicle-2)")->needs("--security");
  CLI11_PARSE(app, argc, argv);
  const skein::Scenario sc = skein::config::load_scenario(scenario);
  sd::Credentials cred;
  if (!security.empty())
    if (const std::string e = sd::load_credentials(security, as, &cred); !e.empty()) {
      std::fprintf(stderr, "skein-hostile: %s\n", e.c_str());
      return 2;
    }
  nlohmann::json log = {{"allowed", nlohmann::json::array()}, {"denied", nlohmann::json::array()}};
  sd::Participant pp(domain, security.empty() ? nullptr : &cred);
  const sd::Qos sq = sd::state_qos(sd::ClockMode::Realtime), rq = sd::ref_qos(sd::ClockMode::Realtime);
  sd::Qos rsq = sq, rrq = rq;  // its readers hear others only, never its own forgeries
  dds_qset_ignorelocal(const_cast<dds_qos_t*>(rsq.get()), DDS_IGNORELOCAL_PARTICIPANT);
  dds_qset_ignorelocal(const_cast<dds_qos_t*>(rrq.get()), DDS_IGNORELOCAL_PARTICIPANT);
  auto mission = attempt<sd::Topic>(log, "topic skein_mission", pp, &skein_msg_MissionCommand_desc, "skein_mission", sd::control_qos());
  auto presence = attempt<sd::Topic>(log, "topic skein_presence", pp, &skein_msg_Presence_desc, "skein_presence", sd::control_qos());
  auto state1 = attempt<sd::Topic>(log, "topic " + sd::state_topic(1), pp, &skein_msg_VehicleState_desc, sd::state_topic(1), sq);
  auto ref1 = attempt<sd::Topic>(log, "topic " + sd::ref_topic(1), pp, &skein_msg_FormationReference_desc, sd::ref_topic(1), rq);
  auto ref2 = attempt<sd::Topic>(log, "topic " + sd::ref_topic(2), pp, &skein_msg_FormationReference_desc, sd::ref_topic(2), rq);
  std::optional<sd::Writer<skein_msg_MissionCommand>> mw;
  std::optional<sd::Writer<skein_msg_Presence>> pw;
  std::optional<sd::Writer<skein_msg_VehicleState>> sw;
  std::optional<sd::Writer<skein_msg_FormationReference>> rw;
  std::optional<sd::Reader<skein_msg_VehicleState>> sr;
  std::optional<sd::Reader<skein_msg_FormationReference>> rr;
  if (mission) mw = attempt<sd::Writer<skein_msg_MissionCommand>>(log, "write skein_mission", pp, *mission, sd::control_qos());
  if (presence) pw = attempt<sd::Writer<skein_msg_Presence>>(log, "write skein_presence", pp, *presence, sd::control_qos());
  if (state1) {
    sw = attempt<sd::Writer<skein_msg_VehicleState>>(log, "write " + sd::state_topic(1), pp, *state1, sq);
    sr = attempt<sd::Reader<skein_msg_VehicleState>>(log, "read " + sd::state_topic(1), pp, *state1, rsq);
  }
  if (ref1) rw = attempt<sd::Writer<skein_msg_FormationReference>>(log, "write " + sd::ref_topic(1), pp, *ref1, rq);
  if (ref2) rr = attempt<sd::Reader<skein_msg_FormationReference>>(log, "read " + sd::ref_topic(2), pp, *ref2, rrq);
  usleep(1500000);  // discovery

  int read = 0, sent = 0, copies = 0;
  skein_msg_VehicleState last_state{};
  bool have_state = false;
  std::optional<skein::FormationRefMsg> last_ref;
  for (int r = 0; r < repeat; ++r) {
    if (sr) sr->take([&](const skein_msg_VehicleState& s, const dds_sample_info_t& i) {
      if (!i.valid_data) return;
      ++read;
      last_state = s;
      have_state = true;
    });
    if (rr) rr->take([&](const skein_msg_FormationReference& w, const dds_sample_info_t& i) {
      if (!i.valid_data) return;
      ++read;
      skein::FormationRefMsg m;
      if (sd::from_wire(w, &m).empty()) last_ref = m;
    });
    if (mw) {
      skein_msg_MissionCommand stop{};
      stop.origin_id = 0;
      stop.scenario_hash = sc.hash;
      stop.clock_mode = 1;
      stop.speed = 1.0;
      stop.stop = true;
      mw->write(stop);
      ++sent;
    }
    if (pw) {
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
      pw->write(p);
      ++sent;
    }
    if (sw) {
      skein::VehicleStateMsg m;
      m.vehicle_id = 1;
      m.step = 1000000000000LL;
      m.role = skein::Role::Follower;
      m.p_W = m.truth_p_W = Eigen::Vector3d(0, 0, 10);
      m.term = 1;
      skein_msg_VehicleState w{};
      sd::to_wire(m, sd::WireStamp{sc.hash, sd::wall_ns()}, &w);
      sw->write(w);
      ++sent;
      if (have_state) {  // the real state, displaced: plausible in every field
        skein_msg_VehicleState f = last_state;
        f.step += 1;
        f.p_W_m.x += 3.0;
        f.truth_p_W_m.x += 3.0;
        f.source_time_ns = sd::wall_ns();
        sw->write(f);
        ++sent;
        ++copies;
      }
    }
    if (rw && last_ref) {  // follower 2's horizon, as follower 1's: it would fly one into the other
      skein::FormationRefMsg m = *last_ref;
      m.follower_id = 1;
      m.issue_step += 1;
      sd::WireReference buf(static_cast<std::uint32_t>(m.p_W.size()));
      sd::to_wire(m, sd::WireStamp{sc.hash, sd::wall_ns()}, buf.get());
      rw->write(*buf.get());
      ++sent;
      ++copies;
    }
    usleep(static_cast<useconds_t>(every_ms) * 1000);
  }
  log["rounds"] = repeat;
  log["samples_read"] = read;
  log["samples_sent"] = sent;
  log["plausible_copies_sent"] = copies;
  log["matched"] = {{"state_readers", sw ? sw->matched() : 0}, {"state_writers", sr ? sr->matched() : 0},
                    {"ref_readers", rw ? rw->matched() : 0}, {"ref_writers", rr ? rr->matched() : 0},
                    {"mission_readers", mw ? mw->matched() : 0}, {"presence_readers", pw ? pw->matched() : 0}};
  std::printf("%s\n", log.dump().c_str());
  return 0;
}
