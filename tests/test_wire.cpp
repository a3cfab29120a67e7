// IDL <-> domain conversions: exact round trips, and malformed or non-finite samples rejected.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "skein/dds/cdr.hpp"
#include "skein/dds/convert.hpp"
#include "skein/link/rtps.hpp"
#include "skein/link/wire_bytes.hpp"

using namespace skein;

namespace {
skein::VehicleStateMsg sample_state() {
  skein::VehicleStateMsg m;
  m.vehicle_id = 7;
  m.step = 1234;
  m.t_s = 24.68;
  m.sequence = 99;
  m.role = skein::Role::Follower;
  m.mode = skein::Mode::Extrapolating;
  m.p_W << 1.0 / 3.0, -2.5e-7, 10.0;
  m.v_W << 2.0, 0.1, -0.3;
  m.truth_p_W << 1.5, -2.0, 9.5;
  m.has_slot = true;
  m.term = 3;
  m.slot_id = 2;
  m.missed_deadlines = 7;
  m.max_lateness_ms = 1.25;
  m.truth_v_W << 2.1, 0.2, -0.25;
  m.euler_rad << 0.01, -0.02, 3.1;
  m.w_B << 0.5, -0.25, 1e-9;
  m.thrust_N = 4.6;
  m.attitude_cmd_rad << 0.02, 0.03, 0.0;
  m.accel_z_cmd_mps2 = -0.7;
  m.formation_error_m << 0.001, -0.002, 0.0003;
  m.avoiding_id = 4;
  m.avoid_accel_mps2 << -1.25, 0.5;
  m.consensus_m << 0.125, -0.0625;
  m.safety = skein::SafetyState::Fallback;
  m.safety_accel_mps2 << 0.5, -2.25, 1.125;
  m.safety_stalest_s = 0.48;
  m.plan_tube_m = 0.0825;
  m.plan_tube_rate_mps = 0.0625;
  m.promise_dv_mps = 0.1875;
  m.promise_dv_rate_mps2 = 0.3125;
  m.safety_beyond = true;
  return m;
}
}  // namespace

TEST(Wire, VehicleStateRoundTripsBitForBit) {
  const skein::VehicleStateMsg m = sample_state();
  skein_msg_VehicleState w{};
  dds::to_wire(m, {0xabcdef0123456789ull, 42}, &w);
  EXPECT_EQ(w.scenario_hash, 0xabcdef0123456789ull);
  EXPECT_EQ(w.source_time_ns, 42);
  skein::VehicleStateMsg back;
  ASSERT_EQ(dds::from_wire(w, &back), "");
  EXPECT_EQ(back.vehicle_id, m.vehicle_id);
  EXPECT_EQ(back.step, m.step);
  EXPECT_EQ(back.t_s, m.t_s);
  EXPECT_EQ(back.sequence, m.sequence);
  EXPECT_EQ(back.role, m.role);
  EXPECT_EQ(back.mode, m.mode);
  EXPECT_EQ(back.p_W, m.p_W);
  EXPECT_EQ(back.v_W, m.v_W);
  EXPECT_EQ(back.truth_p_W, m.truth_p_W);
  EXPECT_EQ(back.has_slot, m.has_slot);
  EXPECT_EQ(back.term, m.term);
  EXPECT_EQ(back.slot_id, m.slot_id);
  EXPECT_EQ(back.missed_deadlines, m.missed_deadlines);
  EXPECT_EQ(back.max_lateness_ms, m.max_lateness_ms);
  EXPECT_EQ(back.truth_v_W, m.truth_v_W);
  EXPECT_EQ(back.euler_rad, m.euler_rad);
  EXPECT_EQ(back.w_B, m.w_B);
  EXPECT_EQ(back.thrust_N, m.thrust_N);
  EXPECT_EQ(back.attitude_cmd_rad, m.attitude_cmd_rad);
  EXPECT_EQ(back.accel_z_cmd_mps2, m.accel_z_cmd_mps2);
  EXPECT_EQ(back.formation_error_m, m.formation_error_m);
  EXPECT_EQ(back.avoiding_id, m.avoiding_id);
  EXPECT_EQ(back.avoid_accel_mps2, m.avoid_accel_mps2);
  EXPECT_EQ(back.consensus_m, m.consensus_m);
  EXPECT_EQ(back.safety, m.safety);
  EXPECT_EQ(back.safety_accel_mps2, m.safety_accel_mps2);
  EXPECT_EQ(back.safety_stalest_s, m.safety_stalest_s);
  EXPECT_EQ(back.plan_tube_m, m.plan_tube_m);
  EXPECT_EQ(back.plan_tube_rate_mps, m.plan_tube_rate_mps);
  EXPECT_EQ(back.promise_dv_mps, m.promise_dv_mps);
  EXPECT_EQ(back.promise_dv_rate_mps2, m.promise_dv_rate_mps2);
  EXPECT_EQ(back.safety_beyond, m.safety_beyond);
}

TEST(Wire, MalformedOrNonFiniteStatesAreRejected) {
  skein_msg_VehicleState w{};
  skein::VehicleStateMsg out;
  const auto check = [&](auto mutate, const char* what) {
    dds::to_wire(sample_state(), {}, &w);
    mutate();
    EXPECT_NE(dds::from_wire(w, &out), "") << what;
  };
  check([&] { w.p_W_m.y = std::nan(""); }, "NaN position");
  check([&] { w.v_W_mps.x = INFINITY; }, "infinite velocity");
  check([&] { w.truth_p_W_m.z = std::nan(""); }, "NaN true position");
  check([&] { w.thrust_N = std::nan(""); }, "NaN thrust");
  check([&] { w.formation_error_m.z = -INFINITY; }, "infinite error");
  check([&] { w.vehicle_id = -1; }, "negative id");
  check([&] { w.mode = 9; }, "unknown mode");
  check([&] { w.safety = 4; }, "unknown safety state");
  check([&] { w.role = 5; }, "unknown role");
}

// A compact state (dds.compact_states) carries every real but t_s as a float: what the
// vehicle rounded (round_to_single) comes back exactly, each real within half a float ulp of
// the double it was, and the sample is 252 B of CDR against 436 (with their 4-byte header).
TEST(Wire, CompactStateCarriesTheRoundedStateExactly) {
  const skein::VehicleStateMsg m = sample_state();
  skein::VehicleStateMsg r = m;
  skein::round_to_single(&r);
  EXPECT_EQ(r.t_s, m.t_s);
  EXPECT_EQ(r.p_W.x(), static_cast<double>(static_cast<float>(1.0 / 3.0)));
  EXPECT_NE(r.p_W.x(), m.p_W.x());
  const auto near = [](const auto& a, const auto& b) {
    return ((a - b).array().abs() <= b.array().abs() * 0x1p-24).all();
  };
  const auto single = [](const auto& v) { return (v.template cast<float>().template cast<double>().array() == v.array()).all(); };
  for (const Eigen::Vector3d* v : {&r.p_W, &r.v_W, &r.euler_rad, &r.w_B, &r.attitude_cmd_rad, &r.formation_error_m,
                                   &r.safety_accel_mps2, &r.truth_p_W, &r.truth_v_W})
    EXPECT_TRUE(single(*v)) << v->transpose();
  EXPECT_TRUE(single(r.avoid_accel_mps2) && single(r.consensus_m));
  EXPECT_TRUE(near(r.p_W, m.p_W) && near(r.v_W, m.v_W) && near(r.euler_rad, m.euler_rad) && near(r.w_B, m.w_B) &&
              near(r.formation_error_m, m.formation_error_m) && near(r.truth_p_W, m.truth_p_W) &&
              near(r.truth_v_W, m.truth_v_W) && near(r.safety_accel_mps2, m.safety_accel_mps2));
  skein_msg_CompactVehicleState w{}, from_unrounded{};
  dds::to_wire(r, {0xabcdef0123456789ull, 42}, &w);
  dds::to_wire(m, {0xabcdef0123456789ull, 42}, &from_unrounded);
  EXPECT_EQ(std::memcmp(&w, &from_unrounded, sizeof w), 0);  // the wire rounds as the vehicle does
  skein::VehicleStateMsg back;
  ASSERT_EQ(dds::from_wire(w, &back), "");
  EXPECT_EQ(back.step, r.step);
  EXPECT_EQ(back.t_s, r.t_s);
  EXPECT_EQ(back.sequence, r.sequence);
  EXPECT_EQ(back.p_W, r.p_W);
  EXPECT_EQ(back.v_W, r.v_W);
  EXPECT_EQ(back.euler_rad, r.euler_rad);
  EXPECT_EQ(back.w_B, r.w_B);
  EXPECT_EQ(back.thrust_N, r.thrust_N);
  EXPECT_EQ(back.attitude_cmd_rad, r.attitude_cmd_rad);
  EXPECT_EQ(back.accel_z_cmd_mps2, r.accel_z_cmd_mps2);
  EXPECT_EQ(back.formation_error_m, r.formation_error_m);
  EXPECT_EQ(back.link_latency_s, r.link_latency_s);
  EXPECT_EQ(back.max_lateness_ms, r.max_lateness_ms);
  EXPECT_EQ(back.avoid_accel_mps2, r.avoid_accel_mps2);
  EXPECT_EQ(back.consensus_m, r.consensus_m);
  EXPECT_EQ(back.safety_accel_mps2, r.safety_accel_mps2);
  EXPECT_EQ(back.safety_stalest_s, r.safety_stalest_s);
  EXPECT_EQ(back.plan_tube_m, r.plan_tube_m);
  EXPECT_EQ(back.plan_tube_rate_mps, r.plan_tube_rate_mps);
  EXPECT_EQ(back.promise_dv_mps, r.promise_dv_mps);
  EXPECT_EQ(back.promise_dv_rate_mps2, r.promise_dv_rate_mps2);
  EXPECT_EQ(back.safety_beyond, r.safety_beyond);
  EXPECT_EQ(back.truth_p_W, r.truth_p_W);
  EXPECT_EQ(back.truth_v_W, r.truth_v_W) << std::hexfloat << back.truth_v_W.transpose() << " / " << r.truth_v_W.transpose();
  EXPECT_EQ(back.has_slot, r.has_slot);
  EXPECT_EQ(back.slot_id, r.slot_id);
  EXPECT_EQ(back.safety, r.safety);
  EXPECT_EQ(back.avoiding_id, r.avoiding_id);
  skein_msg_VehicleState full{};
  dds::to_wire(m, {}, &full);
  EXPECT_EQ(dds::to_cdr(&skein_msg_VehicleState_desc, &full).size(), 436u);
  EXPECT_EQ(dds::to_cdr(&skein_msg_CompactVehicleState_desc, &w).size(), 252u);
  w.p_W_m.y = std::nanf("");
  EXPECT_NE(dds::from_wire(w, &back), "");  // checked as a full one is
  dds::to_wire(m, {}, &w);
  w.safety_stalest_s = -1.0f;
  EXPECT_NE(dds::from_wire(w, &back), "");
  dds::to_wire(m, {}, &w);
  w.plan_tube_m = -0.1f;  // a tube is a distance
  EXPECT_NE(dds::from_wire(w, &back), "");
  dds::to_wire(m, {}, &w);
  w.plan_tube_rate_mps = std::nanf("");
  EXPECT_NE(dds::from_wire(w, &back), "");
  dds::to_wire(m, {}, &w);
  w.promise_dv_mps = -0.5f;  // a bound on a speed
  EXPECT_NE(dds::from_wire(w, &back), "");
  dds::to_wire(m, {}, &w);
  w.promise_dv_rate_mps2 = std::nanf("");
  EXPECT_NE(dds::from_wire(w, &back), "");
}

TEST(Wire, FormationReferenceRoundTripsAndRejectsBadSamples) {
  skein::FormationRefMsg m;
  m.follower_id = 3;
  m.leader_id = 0;
  m.issue_step = 50;
  m.issue_t_s = 1.0;
  m.dt_s = 0.02;
  m.sequence = 7;
  m.term = 2;
  m.slot_id = 3;
  for (int j = 0; j <= 100; ++j) {
    m.p_W.emplace_back(0.1 * j, -3.0, 10.0 + 1e-3 * j);
    m.v_W.emplace_back(2.0, 0.0, 0.05);
  }
  dds::WireReference w(512);
  dds::to_wire(m, {5, 6}, w.get());
  skein::FormationRefMsg back;
  ASSERT_EQ(dds::from_wire(*w.get(), &back), "");
  EXPECT_EQ(back.follower_id, 3);
  EXPECT_EQ(back.leader_id, 0);
  EXPECT_EQ(back.issue_step, 50);
  EXPECT_EQ(back.issue_t_s, 1.0);
  EXPECT_EQ(back.dt_s, 0.02);
  EXPECT_EQ(back.sequence, 7u);
  EXPECT_EQ(back.term, 2u);
  EXPECT_EQ(back.slot_id, 3);
  ASSERT_EQ(back.p_W.size(), 101u);
  for (size_t j = 0; j < back.p_W.size(); ++j) {
    EXPECT_EQ(back.p_W[j], m.p_W[j]);
    EXPECT_EQ(back.v_W[j], m.v_W[j]);
  }
  w.get()->p_W_m._buffer[40].x = std::nan("");
  EXPECT_NE(dds::from_wire(*w.get(), &back), "");
  w.get()->p_W_m._buffer[40].x = 0.0;
  w.get()->v_W_mps._length = 3;
  EXPECT_NE(dds::from_wire(*w.get(), &back), "");
  w.get()->v_W_mps._length = 101;
  w.get()->dt_s = 0.0;
  EXPECT_NE(dds::from_wire(*w.get(), &back), "");
}

// The network model charges a channel with these sizes (wire_bytes.hpp): they are what
// Cyclone's serializer makes, for every horizon length and slot count.
TEST(Wire, TheModelsSampleSizesAreTheSerializersOwn) {
  skein_msg_VehicleState full{};
  skein_msg_CompactVehicleState compact{};
  EXPECT_EQ(dds::to_cdr(&skein_msg_VehicleState_desc, &full).size(), skein::state_cdr_bytes(false));
  EXPECT_EQ(dds::to_cdr(&skein_msg_CompactVehicleState_desc, &compact).size(), skein::state_cdr_bytes(true));
  dds::WireReference ref(512);
  dds::WireTrajectory traj(512, 1000);
  for (std::size_t n : {1u, 2u, 3u, 21u, 101u, 501u}) {
    skein::FormationRefMsg r;
    r.p_W.assign(n, Eigen::Vector3d(1, 2, 3));
    r.v_W.assign(n, Eigen::Vector3d(4, 5, 6));
    dds::to_wire(r, {}, ref.get());
    EXPECT_EQ(dds::to_cdr(&skein_msg_FormationReference_desc, ref.get()).size(), skein::reference_cdr_bytes(n)) << n;
    for (std::size_t m : {0u, 1u, 15u}) {
      skein::LeaderTrajectoryMsg t;
      t.p_W = r.p_W;
      t.v_W = r.v_W;
      t.tangent_W.assign(n, Eigen::Vector2d(1, 0));
      for (std::size_t i = 0; i < m; ++i) t.slots.emplace_back(static_cast<int>(i), static_cast<int>(i + 1));
      dds::to_wire(t, {}, traj.get());
      EXPECT_EQ(dds::to_cdr(&skein_msg_LeaderTrajectory_desc, traj.get()).size(), skein::trajectory_cdr_bytes(n, m))
          << n << " samples, " << m << " slots";
    }
  }
}

// What an RTPS message carries, from messages built by the specification's layout: a
// user writer's DATA after an INFO_TS is data whatever follows; a built-in writer's
// (SEDP's publications writer, entity kind 0xc2) is discovery; heartbeats and
// acknowledgements alone are control; a big-endian submessage is walked as well; a
// message cut short or not RTPS at all is not data.
TEST(Rtps, AMessageIsDataDiscoveryOrControlByItsSubmessages) {
  using B = std::vector<unsigned char>;
  const B header = {'R', 'T', 'P', 'S', 2, 5, 1, 16, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  // Appended byte by byte: GCC 12 warns falsely (-Warray-bounds) on inserting a range.
  const auto append = [](B* to, const B& from) {
    for (unsigned char c : from) to->push_back(c);
  };
  const auto sub = [&](unsigned char id, bool little, const B& body) {
    const std::size_t n = body.size();
    B s = {id, static_cast<unsigned char>(little ? 1 : 0), static_cast<unsigned char>(little ? n & 0xff : n >> 8),
           static_cast<unsigned char>(little ? n >> 8 : n & 0xff)};
    append(&s, body);
    return s;
  };
  // DATA's body: extra flags (2), octets to inline QoS (2), reader id (4), writer id (4), ...
  const auto data = [&](unsigned char writer_kind, bool little) {
    B body = {0, 0, 0, 16, 0, 0, 0, 0, 0, 0, 1, writer_kind, 0, 0, 0, 0, 0, 0, 0, 1};
    body.resize(body.size() + 40, 0x55);  // serialized payload
    return sub(0x15, little, body);
  };
  const B info_ts = sub(0x09, true, B(8, 0));
  const B heartbeat = sub(0x07, true, B(28, 0));
  const B acknack = sub(0x06, true, B(24, 0));
  const auto message = [&](std::initializer_list<B> subs) {
    B m = header;
    for (const B& s : subs) append(&m, s);
    return m;
  };
  const auto kind = [](const B& m, std::size_t n = 0) { return skein::rtps_kind(m.data(), n ? n : m.size()); };
  EXPECT_EQ(kind(message({info_ts, data(0x03, true), heartbeat})), skein::RtpsKind::Data);
  EXPECT_EQ(kind(message({info_ts, data(0x02, false)})), skein::RtpsKind::Data);
  EXPECT_EQ(kind(message({info_ts, data(0xc2, true), heartbeat})), skein::RtpsKind::Discovery);
  EXPECT_EQ(kind(message({data(0xc2, true), data(0x03, true)})), skein::RtpsKind::Data);  // user data packed after
  EXPECT_EQ(kind(message({heartbeat, acknack})), skein::RtpsKind::Control);
  EXPECT_EQ(kind(message({info_ts, data(0x03, true)}), header.size() + info_ts.size() + 10), skein::RtpsKind::Control);
  B not_rtps = message({data(0x03, true)});
  not_rtps[0] = 'X';
  EXPECT_EQ(kind(not_rtps), skein::RtpsKind::Other);
}
