// The DDS layer on real Cyclone entities (loopback config, a test-only domain): malformed,
// non-finite or foreign samples are rejected and counted, never delivered; sequence gaps
// count as losses; the rendezvous refuses a duplicate id and a foreign scenario; writers hold
// their instance; lockstep processes run under SCHED_BATCH.
#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <thread>

#include "skein/config/loader.hpp"
#include "skein/control/attitude.hpp"
#include "skein/dds/cdr.hpp"
#include "skein/dds/outbox.hpp"
#include "skein/process/process.hpp"
#include "skein/dds/rendezvous.hpp"
#include "skein/dds/sample_history.hpp"

using namespace skein;

namespace {

// The last domain of this run's slot (scripts/slot.sh: 10 + 20 SKEIN_SLOT + 19), so that
// suites running side by side never share one; without SKEIN_SLOT, a slot from the pid.
const dds_domainid_t kDomain = [] {
  const char* slot = std::getenv("SKEIN_SLOT");
  const int n = slot && *slot ? std::atoi(slot) : static_cast<int>(getpid() % 11);
  return static_cast<dds_domainid_t>(10 + 20 * n + 19);
}();

template <class Pred>
bool eventually(Pred p, double timeout_s = 5.0) {
  const std::int64_t end = dds::wall_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (dds::wall_ns() < end) {
    if (p()) return true;
    usleep(5000);
  }
  return p();
}

skein_msg_VehicleState valid_wire(std::uint64_t hash, std::uint32_t seq) {
  skein::VehicleStateMsg m;
  m.vehicle_id = 3;
  m.step = seq;
  m.sequence = seq;
  m.p_W << 1, 2, 10;
  skein_msg_VehicleState w{};
  dds::to_wire(m, dds::WireStamp{hash, dds::wall_ns()}, &w);
  return w;
}

class Dds : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { process::use_default_dds_config(); }
};

}  // namespace

TEST_F(Dds, DefaultConfigIsTheShippedLoopbackOne) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  ASSERT_NE(uri, nullptr);
  EXPECT_NE(std::string(uri).find("cyclonedds-loopback.xml"), std::string::npos);
}

TEST_F(Dds, BadSamplesAreRejectedAndCountedNeverDelivered) {
  const std::uint64_t hash = 0x1234;
  dds::Participant pp(kDomain);
  dds::StateHistory inbox(pp, {3}, dds::ClockMode::Lockstep, hash, 1000);
  dds::Topic t(pp, &skein_msg_VehicleState_desc, dds::state_topic(3), dds::state_qos(dds::ClockMode::Lockstep));
  dds::Writer<skein_msg_VehicleState> w(pp, t, dds::state_qos(dds::ClockMode::Lockstep));
  ASSERT_TRUE(eventually([&] { return inbox.all_matched() && w.matched() > 0; }));

  auto nan_pos = valid_wire(hash, 1);
  nan_pos.p_W_m.y = std::nan("");
  auto inf_thrust = valid_wire(hash, 2);
  inf_thrust.thrust_N = INFINITY;
  auto foreign = valid_wire(hash + 1, 3);
  auto bad_mode = valid_wire(hash, 4);
  bad_mode.mode = 9;
  auto wrong_id = valid_wire(hash, 5);
  wrong_id.vehicle_id = 4;
  for (const auto* s : {&nan_pos, &inf_thrust, &foreign, &bad_mode, &wrong_id}) w.write(*s);
  w.write(valid_wire(hash, 6));
  w.write(valid_wire(hash, 9));  // 7, 8 never sent: two lost

  ASSERT_TRUE(eventually([&] {
    inbox.poll();
    const auto s = inbox.stats();
    return s.received + s.rejected == 7;
  }));
  const dds::TopicStats s = inbox.stats();
  EXPECT_EQ(s.rejected, 5);
  EXPECT_EQ(s.received, 2);
  EXPECT_EQ(s.lost, 2);
  EXPECT_EQ(inbox.at(3, 1), nullptr);
  EXPECT_EQ(inbox.at(3, 2), nullptr);
  ASSERT_NE(inbox.at(3, 6), nullptr);
  EXPECT_EQ(inbox.latest(3)->msg.step, 9);
  ASSERT_EQ(inbox.rejections().size(), 5u);
  EXPECT_NE(inbox.rejections()[0].find("non-finite"), std::string::npos);
  EXPECT_NE(inbox.rejections()[2].find("scenario hash"), std::string::npos);
}

// A relay's batch (skein_states) is read state by state with the checks of a state's own
// topic: the valid one is kept, the non-finite and the foreign one are rejected and counted,
// one for a vehicle this history does not listen to is skipped (not its business, not an
// error), and a gap in a vehicle's sequence numbers is a loss, as on its own topic.
TEST_F(Dds, RelayedStatesAreCheckedOneByOne) {
  const std::uint64_t hash = 0x5678;
  dds::Participant pp(kDomain);
  dds::StateHistory inbox(pp, {3, 5}, dds::ClockMode::Lockstep, hash, 1000, /*per_id=*/false);
  inbox.take_batches(pp, dds::ClockMode::Lockstep);
  dds::Topic t(pp, dds::batch_type(), dds::batch_topic(), dds::state_qos(dds::ClockMode::Lockstep));
  dds::Writer<skein_msg_StateBatch> w(pp, t, dds::state_qos(dds::ClockMode::Lockstep));
  ASSERT_TRUE(eventually([&] { return inbox.all_matched() && w.matched() > 0; }));

  auto three = valid_wire(hash, 1);
  auto nan_five = valid_wire(hash, 1);
  nan_five.vehicle_id = 5;
  nan_five.v_W_mps.x = std::nan("");
  auto foreign = valid_wire(hash + 1, 2);
  auto unheard = valid_wire(hash, 1);
  unheard.vehicle_id = 7;
  auto three_later = valid_wire(hash, 4);  // 2, 3 never relayed: two lost
  std::vector<skein_msg_VehicleState> states{three, nan_five, foreign, unheard, three_later};
  skein_msg_StateBatch b{};
  b.relay_id = 0;
  b.sequence_no = 1;
  b.states._buffer = states.data();
  b.states._length = b.states._maximum = static_cast<std::uint32_t>(states.size());
  b.states._release = false;
  ASSERT_TRUE(w.write(b));

  ASSERT_TRUE(eventually([&] {
    inbox.poll();
    const auto s = inbox.stats();
    return s.received + s.rejected == 4;
  }));
  const dds::TopicStats s = inbox.stats();
  EXPECT_EQ(s.topic, dds::batch_topic());
  EXPECT_EQ(s.received, 2);
  EXPECT_EQ(s.rejected, 2);
  EXPECT_EQ(s.lost, 2);
  ASSERT_NE(inbox.at(3, 1), nullptr);
  EXPECT_EQ(inbox.at(3, 1)->msg.p_W.z(), 10.0);
  EXPECT_EQ(inbox.latest(3)->msg.step, 4);
  EXPECT_EQ(inbox.latest(5), nullptr);
  EXPECT_EQ(s.rejected_by_reason.count("another scenario"), 1u);
}

// Each sample is timed twice: on arrival in the reader (a listener in Cyclone's receive
// thread) and when the application takes it, later. Every sample's arrival comes before its
// take, so each arrival percentile is at most the take's; arrival counts every valid sample,
// before any check, so the foreign one too.
TEST_F(Dds, ArrivalIsTimedBeforeTheTakeForEverySample) {
  const std::uint64_t hash = 0x1234;
  dds::Participant pp(kDomain);
  dds::StateHistory inbox(pp, {3}, dds::ClockMode::Lockstep, hash, 1000);
  inbox.time_arrivals();
  dds::Topic t(pp, &skein_msg_VehicleState_desc, dds::state_topic(3), dds::state_qos(dds::ClockMode::Lockstep));
  dds::Writer<skein_msg_VehicleState> w(pp, t, dds::state_qos(dds::ClockMode::Lockstep));
  ASSERT_TRUE(eventually([&] { return inbox.all_matched() && w.matched() > 0; }));
  for (std::uint32_t seq = 1; seq <= 20; ++seq) w.write(valid_wire(hash, seq));
  w.write(valid_wire(hash + 1, 21));
  ASSERT_TRUE(eventually([&] { return inbox.stats().arrival_us.size() == 21; }));
  usleep(20000);  // the takes come later than the arrivals
  inbox.poll();
  const dds::TopicStats s = inbox.stats();
  EXPECT_EQ(s.received, 20);
  EXPECT_EQ(s.rejected, 1);
  EXPECT_EQ(s.arrival_us.size(), 21u);
  for (double p : {0.0, 0.5, 0.9, 1.0}) {
    EXPECT_GT(s.arrival_percentile_us(p), 0.0);
    EXPECT_LE(s.arrival_percentile_us(p), s.latency_percentile_us(p)) << "p = " << p;
  }
  EXPECT_GE(s.latency_percentile_us(0.0), 20000.0);  // taken after the 20 ms wait
  dds::StateHistory untimed(pp, {3}, dds::ClockMode::Lockstep, hash, 1000);
  EXPECT_TRUE(untimed.stats().arrival_us.empty());
  EXPECT_TRUE(std::isnan(untimed.stats().arrival_percentile_us(0.5)));
}

TEST_F(Dds, RendezvousRefusesTheLaterDuplicateAndForeignScenario) {
  dds::Participant pp(kDomain);
  dds::Rendezvous first(pp, dds::Identity{false, 1, 0xabc, dds::ClockMode::Lockstep});
  first.announce(false);
  usleep(2000);  // the second starts strictly later
  dds::Rendezvous dup(pp, dds::Identity{false, 1, 0xabc, dds::ClockMode::Lockstep});
  dup.announce(false);
  dds::Rendezvous foreign(pp, dds::Identity{false, 2, 0xdef, dds::ClockMode::Lockstep});
  foreign.announce(false);
  dds::Rendezvous other_clock(pp, dds::Identity{false, 3, 0xabc, dds::ClockMode::Realtime});
  other_clock.announce(false);

  std::string dup_msg, foreign_msg, clock_msg;
  ASSERT_TRUE(eventually([&] {
    dup_msg = dup.poll();
    foreign_msg = foreign.poll();
    clock_msg = other_clock.poll();
    return !dup_msg.empty() && !foreign_msg.empty() && !clock_msg.empty();
  }));
  EXPECT_NE(dup_msg.find("vehicle id 1 is already claimed"), std::string::npos) << dup_msg;
  EXPECT_NE(foreign_msg.find("flies scenario"), std::string::npos) << foreign_msg;
  EXPECT_NE(clock_msg.find("lockstep"), std::string::npos) << clock_msg;
  // The first process is never refused, and it counts only compatible vehicles.
  EXPECT_TRUE(first.poll().empty());
  EXPECT_EQ(first.present_vehicles(), (std::set<int>{1}));
}

TEST_F(Dds, RendezvousTellsAVehicleThatLeftFromOneNeverSeen) {
  dds::Participant pp(kDomain), other(kDomain);
  dds::Rendezvous stays(pp, dds::Identity{false, 1, 0xabc, dds::ClockMode::Realtime});
  stays.announce(false);
  {
    dds::Rendezvous goes(other, dds::Identity{false, 2, 0xabc, dds::ClockMode::Realtime});
    goes.announce(false);
    ASSERT_TRUE(eventually([&] { return stays.poll().empty() && stays.present_vehicles().count(2) > 0; }));
  }
  ASSERT_TRUE(eventually([&] { return stays.poll().empty() && stays.present_vehicles().count(2) == 0; }));
  EXPECT_EQ(stays.departed_vehicles(), (std::set<int>{2}));  // heard, then gone; 3 was never seen
}

// A Writer holds the instance it writes. Cyclone 0.10 frees the key-map entry
// of an unheld instance after each write of a writer that keeps no history (realtime
// states: best-effort, volatile), which wakes its gc thread every time. The oracle is
// Cyclone's own instance lookup: a held instance is still known after the write; the raw
// dds_write beside it shows the cause (if a Cyclone release stops freeing, that half fails
// and this workaround can go).
TEST_F(Dds, WriterHoldsItsInstanceBetweenWrites) {
  dds::Participant pp(kDomain);
  const dds::Qos q = dds::state_qos(dds::ClockMode::Realtime);
  dds::Topic held_topic(pp, &skein_msg_VehicleState_desc, dds::state_topic(3), q);
  dds::Topic raw_topic(pp, &skein_msg_VehicleState_desc, dds::state_topic(4), q);
  dds::Writer<skein_msg_VehicleState> held(pp, held_topic, q);
  dds::Writer<skein_msg_VehicleState> raw(pp, raw_topic, q);
  // The key map is the domain's, by type and key: the two must differ in key.
  const skein_msg_VehicleState s = valid_wire(1, 1);
  skein_msg_VehicleState r = s;
  r.vehicle_id = 4;
  EXPECT_EQ(dds_lookup_instance(held.get(), &s), DDS_HANDLE_NIL);  // nothing written yet
  for (std::uint32_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(held.write(s));
    ASSERT_EQ(dds_write(raw.get(), &r), DDS_RETCODE_OK);
    EXPECT_NE(dds_lookup_instance(held.get(), &s), DDS_HANDLE_NIL) << "write " << i;
    EXPECT_EQ(dds_lookup_instance(raw.get(), &r), DDS_HANDLE_NIL) << "write " << i;
  }
}

// Per-follower references with the election on: the scenario's leader holds a writer for
// every other vehicle from the start; an heir creates its writers when it first leads, so a
// swarm holds N reference writers, not N(N - 1). The oracle is the followers'
// side: how many writers a reader of skein_ref_2 has matched.
TEST_F(Dds, AnHeirCreatesItsReferenceWritersWhenItFirstLeads) {
  const skein::Scenario sc = config::load_scenario(SKEIN_SOURCE_DIR "/scenarios/faults/leader_lost.yaml");
  ASSERT_TRUE(sc.controller.election);
  ASSERT_FALSE(sc.controller.trajectory_references);
  ASSERT_EQ(sc.spec(0).role, skein::Role::Leader);
  dds::Participant pp(kDomain);
  const dds::Qos q = dds::ref_qos(dds::ClockMode::Realtime);
  dds::Topic t(pp, &skein_msg_FormationReference_desc, dds::ref_topic(2), q);
  dds::Reader<skein_msg_FormationReference> follower(pp, t, q);
  dds::Outbox leader(pp, sc, 0, dds::ClockMode::Realtime);
  dds::Outbox heir(pp, sc, 1, dds::ClockMode::Realtime);
  ASSERT_TRUE(eventually([&] { return follower.matched() == 1; }));
  usleep(100000);
  EXPECT_EQ(follower.matched(), 1) << "the heir has a writer before it leads";

  skein::FormationRefMsg ref;
  ref.follower_id = 2;
  ref.leader_id = 1;
  ref.term = 2;
  ref.dt_s = sc.control_dt_s;
  ref.p_W.assign(static_cast<std::size_t>(sc.controller.horizon_steps + 1), Eigen::Vector3d(1, 2, 10));
  ref.v_W.assign(ref.p_W.size(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(heir.publish(ref));
  EXPECT_TRUE(eventually([&] { return follower.matched() == 2; }));
  ref.follower_id = 1;
  EXPECT_THROW(heir.publish(ref), std::logic_error);  // never to itself
  ref.follower_id = 99;
  EXPECT_THROW(heir.publish(ref), std::logic_error);  // nor to a vehicle the scenario does not have
}

// What an outbox counts it sent: one datagram per other process that reads (a reader in
// its own participant is served in memory), one under multicast, each of the state's
// serialized size plus 84 B of headers.
TEST_F(Dds, TheOutboxCountsOneDatagramPerOtherProcessThatReads) {
  const skein::Scenario sc = config::load_scenario(SKEIN_SOURCE_DIR "/scenarios/square_straight.yaml");
  dds::Participant pp(kDomain), other1(kDomain), other2(kDomain);
  const dds::Qos q = dds::state_qos(dds::ClockMode::Realtime);
  dds::Topic t0(pp, &skein_msg_VehicleState_desc, dds::state_topic(0), q), t1(other1, &skein_msg_VehicleState_desc, dds::state_topic(0), q),
      t2(other2, &skein_msg_VehicleState_desc, dds::state_topic(0), q);
  dds::Reader<skein_msg_VehicleState> local(pp, t0, q), r1(other1, t1, q), r2(other2, t2, q), r2b(other2, t2, q);
  for (const bool multicast : {false, true}) {
    dds::Outbox out(pp, sc, 0, dds::ClockMode::Realtime, false, multicast);
    ASSERT_TRUE(eventually([&] { return r1.matched() == 1 && r2.matched() == 1 && r2b.matched() == 1 && local.matched() == 1; }));
    skein::VehicleStateMsg m;
    m.vehicle_id = 0;
    m.p_W << 0, 0, 10;
    for (int k = 0; k < 5; ++k) {
      m.step = k;
      ASSERT_TRUE(out.publish(m));
    }
    const auto sent = out.sent();
    ASSERT_EQ(sent.size(), 1u);
    const dds::SendTally& s = sent.at("states");
    const std::int64_t copies = multicast ? 1 : 2;  // other1, other2 (two readers, one datagram)
    EXPECT_EQ(s.samples, 5);
    EXPECT_EQ(s.datagrams, 5 * copies) << (multicast ? "multicast" : "unicast");
    EXPECT_EQ(s.bytes, 5 * copies * (436 + 84));
  }
}

// Lockstep's scheduling (process::schedule_lockstep), read back from the kernel.
// sched_setscheduler(0) sets the calling thread's policy, so each case runs on a thread of
// its own and leaves the test's threads as they were.
TEST(LockstepScheduling, BatchByDefaultNormalOnRequestAndAnUnknownValueWarns) {
  const auto policy_after = [](const char* env, std::string* warning) {
    int policy = -1;
    std::thread([&] {
      if (env) setenv("SKEIN_LOCKSTEP_SCHED", env, 1);
      else unsetenv("SKEIN_LOCKSTEP_SCHED");
      *warning = process::schedule_lockstep();
      policy = sched_getscheduler(0);
    }).join();
    unsetenv("SKEIN_LOCKSTEP_SCHED");
    return policy;
  };
  std::string warning;
  EXPECT_EQ(policy_after(nullptr, &warning), SCHED_BATCH);
  EXPECT_EQ(warning, "");
  EXPECT_EQ(policy_after("batch", &warning), SCHED_BATCH);
  EXPECT_EQ(policy_after("normal", &warning), SCHED_OTHER);
  EXPECT_EQ(warning, "");
  EXPECT_EQ(policy_after("fifo", &warning), SCHED_OTHER);
  EXPECT_NE(warning.find("SKEIN_LOCKSTEP_SCHED must be batch or normal, got 'fifo'"), std::string::npos) << warning;
}

// The bytes a reader takes are the ones the writer's serializer made, and to_cdr (Cyclone's
// serializer, called directly, as skein sim does for its MCAP files) makes the same bytes;
// the sample decoded from them is the one written, a sequence-holding type too.
TEST_F(Dds, CdrOfAWrittenSampleIsItsWireBytes) {
  const std::uint64_t hash = 0x1234;
  dds::Participant pp(kDomain);
  const dds::Qos q = dds::state_qos(dds::ClockMode::Lockstep);
  dds::Topic st(pp, &skein_msg_VehicleState_desc, dds::state_topic(3), q);
  dds::Writer<skein_msg_VehicleState> sw(pp, st, q);
  dds::Reader<skein_msg_VehicleState> sr(pp, st, q);
  dds::Topic rt(pp, &skein_msg_FormationReference_desc, dds::ref_topic(4), q);
  dds::Writer<skein_msg_FormationReference> rw(pp, rt, q);
  dds::Reader<skein_msg_FormationReference> rr(pp, rt, q);
  ASSERT_TRUE(eventually([&] { return sw.matched() > 0 && rw.matched() > 0 && sr.matched() > 0 && rr.matched() > 0; }));

  skein_msg_VehicleState state = valid_wire(hash, 7);
  state.thrust_N = 14.715;
  state.slot_id = -1;
  skein::FormationRefMsg ref;
  ref.follower_id = 4;
  ref.leader_id = 1;
  ref.issue_step = 12;
  ref.dt_s = 0.05;
  for (int j = 0; j < 21; ++j) {
    ref.p_W.emplace_back(j, -j, 10 + 0.25 * j);
    ref.v_W.emplace_back(1, 0.5, -0.125 * j);
  }
  dds::WireReference wire_ref(64);
  dds::to_wire(ref, dds::WireStamp{hash, 99}, wire_ref.get());
  sw.write(state);
  rw.write(*wire_ref.get());

  std::string state_bytes, ref_bytes;
  skein_msg_VehicleState got_state{};
  skein::FormationRefMsg got_ref;
  ASSERT_TRUE(eventually([&] {
    sr.take_cdr([&](const skein_msg_VehicleState& s, const dds_sample_info_t& info, std::string_view b) {
      if (!info.valid_data) return;
      got_state = s;
      state_bytes = b;
    });
    rr.take_cdr([&](const skein_msg_FormationReference& r, const dds_sample_info_t& info, std::string_view b) {
      if (!info.valid_data) return;
      EXPECT_EQ(dds::from_wire(r, &got_ref), "");
      ref_bytes = b;
    });
    return !state_bytes.empty() && !ref_bytes.empty();
  }));
  EXPECT_EQ(state_bytes, dds::to_cdr(&skein_msg_VehicleState_desc, &state));
  EXPECT_EQ(ref_bytes, dds::to_cdr(&skein_msg_FormationReference_desc, wire_ref.get()));
  EXPECT_EQ(state_bytes.substr(0, 4), std::string("\x00\x01\x00\x00", 4));  // CDR_LE, no options
  EXPECT_EQ(dds::to_cdr(&skein_msg_VehicleState_desc, &got_state), state_bytes);  // decoded as written
  ASSERT_EQ(got_ref.p_W.size(), 21u);
  EXPECT_EQ(got_ref.p_W[20], ref.p_W[20]);
  EXPECT_EQ(got_ref.v_W[7], ref.v_W[7]);
  dds::CdrEncoder enc;
  skein::VehicleStateMsg m;
  ASSERT_EQ(dds::from_wire(state, &m), "");
  EXPECT_EQ(enc.state(m, dds::WireStamp{hash, state.source_time_ns}), state_bytes);
  EXPECT_EQ(enc.reference(ref, dds::WireStamp{hash, 99}), ref_bytes);

  // A disposed instance comes as a key-only sample: taken, and not handed over.
  sw.unregister(state);
  int taken = 0, handed = 0;
  eventually([&] {
    taken += sr.take_cdr([&](const skein_msg_VehicleState&, const dds_sample_info_t&, std::string_view) { ++handed; });
    return taken > 0;
  });
  EXPECT_EQ(taken, 1);
  EXPECT_EQ(handed, 0);
}

// Under either naming a sample has the same bytes: the ROS 2 types (idl/ros2, generated
// from the IDL) differ only in their names and in the flight data's missing key.
TEST_F(Dds, BothNamingsPutTheSameBytesOnTheWire) {
  skein_msg_VehicleState state = valid_wire(0x1234, 7);
  state.slot_id = -1;
  state.avoiding_id = 2;
  dds::WireReference ref(8);
  skein::FormationRefMsg r;
  r.follower_id = 2;
  r.p_W = {Eigen::Vector3d(1, 2, 3)};
  r.v_W = {Eigen::Vector3d(4, 5, 6)};
  dds::to_wire(r, dds::WireStamp{1, 2}, ref.get());
  skein_msg_Presence presence{};
  presence.token = 0xdeadbeef;
  std::strcpy(presence.host, "vm");
  skein_msg_MissionCommand mission{};
  mission.start_epoch_ns = 42;
  const std::pair<const void*, const char*> samples[] = {
      {&state, "VehicleState"}, {ref.get(), "FormationReference"}, {&presence, "Presence"}, {&mission, "MissionCommand"}};
  const dds_topic_descriptor_t* skein_types[] = {dds::state_type(), dds::ref_type(), dds::presence_type(), dds::mission_type()};
  dds::set_naming(dds::Naming::Ros2);
  const dds_topic_descriptor_t* ros2_types[] = {dds::state_type(), dds::ref_type(), dds::presence_type(), dds::mission_type()};
  EXPECT_EQ(dds::state_topic(3), "rt/skein/vehicle_3/state");
  EXPECT_EQ(dds::ref_topic(3), "rt/skein/vehicle_3/reference");
  EXPECT_EQ(dds::trajectory_topic(), "rt/skein/trajectory");
  dds::set_naming(dds::Naming::Skein);
  EXPECT_EQ(dds::state_topic(3), "skein_state_3");
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(std::string(ros2_types[i]->m_typename), std::string("skein_msgs::msg::dds_::") + samples[i].second + "_");
    EXPECT_EQ(dds::to_cdr(ros2_types[i], samples[i].first), dds::to_cdr(skein_types[i], samples[i].first)) << samples[i].second;
  }
  EXPECT_EQ(ros2_types[0]->m_nkeys, 0u);  // flight data: keyless, as ROS 2 messages are
  EXPECT_EQ(ros2_types[1]->m_nkeys, 0u);
  EXPECT_EQ(ros2_types[2]->m_nkeys, 1u);  // presence: one instance per process
}

// The real-time send periods (dds.state_period_steps, dds.reference_period_steps): a state
// goes out every P steps and at once when what the others act on changes; the wire's
// sequence counts what was sent (a gap is still a loss); a leader's trajectory goes out
// every P steps and at once on a new term. Lockstep sends every step.
TEST_F(Dds, SendPeriodsHoldBackAllButChanges) {
  skein::Scenario sc = config::load_scenario(SKEIN_SOURCE_DIR "/scenarios/network/square_turns_radio.yaml");
  ASSERT_TRUE(sc.controller.trajectory_references);
  sc.state_period_steps = 3;
  sc.reference_period_steps = 5;
  dds::Participant pp(kDomain);
  const dds::Qos q = dds::state_qos(dds::ClockMode::Realtime);
  dds::Topic st(pp, &skein_msg_VehicleState_desc, dds::state_topic(0), q);
  dds::Reader<skein_msg_VehicleState> states(pp, st, q);
  const dds::Qos rq = dds::ref_qos(dds::ClockMode::Realtime);
  dds::Topic tt(pp, &skein_msg_LeaderTrajectory_desc, dds::trajectory_topic(), rq);
  dds::Reader<skein_msg_LeaderTrajectory> trajs(pp, tt, rq);
  dds::Outbox out(pp, sc, 0, dds::ClockMode::Realtime);
  ASSERT_TRUE(eventually([&] { return states.matched() == 1 && trajs.matched() == 1; }));

  skein::VehicleStateMsg m;
  m.vehicle_id = 0;
  m.role = skein::Role::Leader;
  m.p_W << 0, 0, 10;
  skein::LeaderTrajectoryMsg t;
  t.leader_id = 0;
  t.dt_s = sc.control_dt_s;
  t.term = 1;
  const auto n = static_cast<std::size_t>(sc.controller.horizon_steps + 1);
  t.p_W.assign(n, Eigen::Vector3d(0, 0, 10));
  t.v_W.assign(n, Eigen::Vector3d::Zero());
  t.tangent_W.assign(n, Eigen::Vector2d(1, 0));
  for (int k = 0; k < 12; ++k) {
    m.step = t.issue_step = k;
    m.mode = k >= 7 ? skein::Mode::Extrapolating : skein::Mode::Tracking;  // a change at 7
    t.term = k >= 8 ? 2 : 1;                                                // a new term at 8
    ASSERT_TRUE(out.publish(m));
    ASSERT_EQ(out.publish_leading({}, &t), 0);
  }
  std::vector<std::pair<std::int64_t, std::uint32_t>> got;  // step, sequence
  std::vector<std::int64_t> got_traj;
  ASSERT_TRUE(eventually([&] {
    states.take([&](const skein_msg_VehicleState& w, const dds_sample_info_t& i) {
      if (i.valid_data) got.emplace_back(w.step, w.sequence_no);
    });
    trajs.take([&](const skein_msg_LeaderTrajectory& w, const dds_sample_info_t& i) {
      if (i.valid_data) got_traj.push_back(w.issue_step);
    });
    return got.size() >= 5 && got_traj.size() >= 3;
  }));
  usleep(100000);
  states.take([&](const skein_msg_VehicleState& w, const dds_sample_info_t&) { got.emplace_back(w.step, w.sequence_no); });
  trajs.take([&](const skein_msg_LeaderTrajectory& w, const dds_sample_info_t&) { got_traj.push_back(w.issue_step); });
  const std::vector<std::pair<std::int64_t, std::uint32_t>> want = {{0, 1}, {3, 2}, {6, 3}, {7, 4}, {10, 5}};
  EXPECT_EQ(got, want);
  EXPECT_EQ(out.states_held_back(), 7);
  // Reference period 5: steps 0 and 5, then the new term at 8 at once.
  EXPECT_EQ(got_traj, (std::vector<std::int64_t>{0, 5, 8}));
  EXPECT_EQ(out.held_back(), 9);
}

// Under dds.compact_states a state travels as CompactVehicleState on its usual topic: the
// outbox writes it, a history takes it, and what arrives is exactly what the vehicle rounded
// (round_to_single); its bytes are what CdrEncoder makes for skein sim's recording.
TEST_F(Dds, CompactStatesArriveAsTheVehicleRoundedThem) {
  skein::Scenario sc = config::load_scenario(SKEIN_SOURCE_DIR "/scenarios/network/square_turns_radio.yaml");
  ASSERT_TRUE(sc.compact_states);
  dds::set_compact_states(true);
  struct Reset {
    ~Reset() { dds::set_compact_states(false); }
  } reset;
  EXPECT_STREQ(dds::state_type()->m_typename, "skein::msg::CompactVehicleState");
  dds::Participant pp(kDomain);
  dds::StateHistory inbox(pp, {1}, dds::ClockMode::Lockstep, sc.hash, 100);
  std::string tapped;
  inbox.tap([&](const dds::StateHistory::Tapped& t) { tapped = t.cdr; });
  dds::Outbox out(pp, sc, 1, dds::ClockMode::Lockstep);
  ASSERT_TRUE(eventually([&] { return inbox.all_matched(); }));
  skein::VehicleStateMsg m;
  m.vehicle_id = 1;
  m.step = 5;
  m.t_s = 0.1;
  m.p_W << 1.0 / 3.0, -50.2, 10.0;
  m.v_W << 0.1, 2.0 / 3.0, -0.3;
  m.euler_rad << 0.01, -0.02, 1.0 / 7.0;
  m.truth_p_W = m.p_W + Eigen::Vector3d(1e-3, 0, 0);
  m.formation_error_m << 0.001, 0.002, -0.003;
  skein::round_to_single(&m);
  m.thrust_tilt = skein::thrust_tilt(m.euler_rad);
  ASSERT_TRUE(out.publish(m));
  ASSERT_TRUE(eventually([&] { return inbox.poll() > 0; }));
  const auto* got = inbox.at(1, 5);
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(got->msg.p_W, m.p_W);
  EXPECT_EQ(got->msg.v_W, m.v_W);
  EXPECT_EQ(got->msg.euler_rad, m.euler_rad);
  EXPECT_EQ(got->msg.thrust_tilt, m.thrust_tilt);
  EXPECT_EQ(got->msg.truth_p_W, m.truth_p_W);
  EXPECT_EQ(got->msg.formation_error_m, m.formation_error_m);
  EXPECT_EQ(got->msg.t_s, m.t_s);
  dds::CdrEncoder enc(sc.controller.reference_knot_steps, true);
  EXPECT_EQ(tapped, enc.state(m, dds::WireStamp{sc.hash, got->source_ns}));
  EXPECT_EQ(tapped.size(), 252u);
}
