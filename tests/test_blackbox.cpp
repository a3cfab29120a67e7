// The black box: a state message written as a record and read back equals the one written,
// bit for bit (seeded random messages, every field); malformed cells are refused; a black
// box written by the agents' writer reads back whole, a last line cut short is skipped, and
// a file that is not a black box is refused by name.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "skein/link/record.hpp"
#include "skein/link/blackbox.hpp"
#include "skein/plant/random.hpp"
#include "skein/link/blackbox.hpp"

using namespace skein;

namespace {

skein::VehicleStateMsg random_message(plant::Rng& g) {
  auto d = [&] { return g.normal() * std::pow(10.0, static_cast<int>(g.uniform() * 12) - 6); };
  auto v3 = [&] { return Eigen::Vector3d(d(), d(), d()); };
  skein::VehicleStateMsg m;
  m.vehicle_id = static_cast<std::int32_t>(g.next_u64() % 200);
  m.step = static_cast<std::int64_t>(g.next_u64() % 1000000);
  m.t_s = d();
  m.sequence = static_cast<std::uint32_t>(g.next_u64());
  m.role = g.uniform() < 0.5 ? skein::Role::Leader : skein::Role::Follower;
  m.mode = static_cast<skein::Mode>(g.next_u64() % 3);
  m.p_W = v3();
  m.v_W = v3();
  m.euler_rad = v3();
  m.w_B = v3();
  m.thrust_N = d();
  m.attitude_cmd_rad = v3();
  m.accel_z_cmd_mps2 = d();
  m.formation_error_m = v3();
  m.has_slot = g.uniform() < 0.5;
  m.term = static_cast<std::uint32_t>(g.next_u64());
  m.slot_id = static_cast<std::int32_t>(g.next_u64() % 20) - 1;
  m.missed_deadlines = static_cast<std::uint32_t>(g.next_u64() % 1000);
  m.max_lateness_ms = d();
  m.avoiding_id = static_cast<std::int32_t>(g.next_u64() % 20) - 1;
  m.avoid_accel_mps2 = Eigen::Vector2d(d(), d());
  m.consensus_m = Eigen::Vector2d(d(), d());
  m.safety = static_cast<skein::SafetyState>(g.next_u64() % 4);
  m.safety_accel_mps2 = v3();
  m.safety_stalest_s = d();
  m.safety_beyond = g.next_u64() % 2 == 1;
  m.plan_tube_m = d();
  m.plan_tube_rate_mps = d();
  m.promise_dv_mps = d();
  m.promise_dv_rate_mps2 = d();
  m.truth_p_W = v3();
  m.truth_v_W = v3();
  return m;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_equal(const skein::VehicleStateMsg& a, const skein::VehicleStateMsg& b) {
  EXPECT_EQ(a.vehicle_id, b.vehicle_id);
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(same_bits(a.t_s, b.t_s));
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.role, b.role);
  EXPECT_EQ(a.mode, b.mode);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(same_bits(a.p_W(i), b.p_W(i)));
    EXPECT_TRUE(same_bits(a.v_W(i), b.v_W(i)));
    EXPECT_TRUE(same_bits(a.euler_rad(i), b.euler_rad(i)));
    EXPECT_TRUE(same_bits(a.w_B(i), b.w_B(i)));
    EXPECT_TRUE(same_bits(a.attitude_cmd_rad(i), b.attitude_cmd_rad(i)));
    EXPECT_TRUE(same_bits(a.formation_error_m(i), b.formation_error_m(i)));
    EXPECT_TRUE(same_bits(a.truth_p_W(i), b.truth_p_W(i)));
    EXPECT_TRUE(same_bits(a.truth_v_W(i), b.truth_v_W(i)));
  }
  EXPECT_TRUE(same_bits(a.thrust_N, b.thrust_N));
  EXPECT_TRUE(same_bits(a.accel_z_cmd_mps2, b.accel_z_cmd_mps2));
  EXPECT_EQ(a.has_slot, b.has_slot);
  EXPECT_EQ(a.term, b.term);
  EXPECT_EQ(a.slot_id, b.slot_id);
  EXPECT_EQ(a.missed_deadlines, b.missed_deadlines);
  EXPECT_TRUE(same_bits(a.max_lateness_ms, b.max_lateness_ms));
  EXPECT_EQ(a.avoiding_id, b.avoiding_id);
  EXPECT_TRUE(same_bits(a.avoid_accel_mps2(0), b.avoid_accel_mps2(0)));
  EXPECT_TRUE(same_bits(a.avoid_accel_mps2(1), b.avoid_accel_mps2(1)));
  EXPECT_TRUE(same_bits(a.consensus_m(0), b.consensus_m(0)));
  EXPECT_TRUE(same_bits(a.consensus_m(1), b.consensus_m(1)));
  EXPECT_EQ(a.safety, b.safety);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(a.safety_accel_mps2(i), b.safety_accel_mps2(i)));
  EXPECT_TRUE(same_bits(a.safety_stalest_s, b.safety_stalest_s));
  EXPECT_EQ(a.safety_beyond, b.safety_beyond);
  EXPECT_TRUE(same_bits(a.plan_tube_m, b.plan_tube_m));
  EXPECT_TRUE(same_bits(a.plan_tube_rate_mps, b.plan_tube_rate_mps));
  EXPECT_TRUE(same_bits(a.promise_dv_mps, b.promise_dv_mps));
  EXPECT_TRUE(same_bits(a.promise_dv_rate_mps2, b.promise_dv_rate_mps2));
}

}  // namespace

TEST(StateRecord, ReadsBackBitForBit) {
  plant::Rng g(20261216);
  const int columns = skein::state_record_columns();
  for (int n = 0; n < 500; ++n) {
    const skein::VehicleStateMsg m = random_message(g);
    std::string line;
    skein::append_state_record(m, &line);
    EXPECT_EQ(static_cast<int>(std::count(line.begin(), line.end(), ',')) + 1, columns);
    skein::VehicleStateMsg back;
    ASSERT_TRUE(skein::parse_state_record(line, &back)) << line;
    expect_equal(m, back);
    ASSERT_TRUE(skein::parse_state_record(line + ",0.5,extra", &back)) << "columns after the record are ignored";
  }
  EXPECT_EQ(static_cast<int>(std::count(skein::state_record_header().begin(), skein::state_record_header().end(), ',')) + 1,
            columns);
}

TEST(StateRecord, RefusesMalformedCells) {
  plant::Rng g(7);
  std::string good;
  skein::append_state_record(random_message(g), &good);
  skein::VehicleStateMsg m;
  m.vehicle_id = 99;
  auto with_cell = [&](int column, const std::string& value) {
    std::vector<std::string> cells;
    std::stringstream ss(good);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    cells[static_cast<size_t>(column)] = value;
    std::string s;
    for (const auto& c : cells) s += (s.empty() ? "" : ",") + c;
    return s;
  };
  EXPECT_FALSE(skein::parse_state_record(good.substr(0, good.rfind(',')), &m)) << "a cell missing";
  EXPECT_FALSE(skein::parse_state_record(with_cell(0, "1.5"), &m)) << "an id is an integer";
  EXPECT_FALSE(skein::parse_state_record(with_cell(1, "12x"), &m));
  EXPECT_FALSE(skein::parse_state_record(with_cell(4, "boss"), &m)) << "role";
  EXPECT_FALSE(skein::parse_state_record(with_cell(5, "circling"), &m)) << "mode";
  EXPECT_FALSE(skein::parse_state_record(with_cell(6, ""), &m)) << "an empty number";
  EXPECT_FALSE(skein::parse_state_record(with_cell(3, "-1"), &m)) << "an unsigned sequence";
  EXPECT_EQ(m.vehicle_id, 99) << "a refused line leaves the message as it was";
}

TEST(BlackBox, ReadsBackWhatTheWriterWroteAndSkipsACutLastLine) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("skein_bb_" + std::to_string(getpid()));
  const std::string path = (dir / "vehicle-3.csv").string();
  plant::Rng g(11);
  std::vector<skein::VehicleStateMsg> written;
  {
    skein::BlackBox box(path, false);
    for (int k = 0; k < 50; ++k) {
      skein::VehicleStateMsg m = random_message(g);
      m.vehicle_id = 3;
      m.step = k;
      ASSERT_TRUE(box.write(m, skein::StepInputs{0.02, 0.04, 2, 123}));
      written.push_back(m);
    }
  }
  {
    skein::BlackBox again(path, true);  // a restarted vehicle appends: no second header
    skein::VehicleStateMsg m = written.back();
    m.step = 49;  // the same step again: the later record wins
    m.thrust_N = 1.25;
    ASSERT_TRUE(again.write(m, skein::StepInputs{}));
    written.back() = m;
  }
  std::ofstream(path, std::ios::app) << "3,50,1.0,7,follower";  // cut short by a full disk
  std::ifstream in(path);
  skein::BlackBoxFlight f;
  skein::read_black_box(in, path, &f);
  EXPECT_EQ(f.records, 51);
  EXPECT_EQ(f.skipped, 1);
  ASSERT_EQ(f.by_step.size(), 50u);
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(f.by_step[k].size(), 1u);
    expect_equal(f.by_step[k][0], written[static_cast<size_t>(k)]);
  }
  std::istringstream other("t_s,step,v0_x_m\n0,0,1\n");
  EXPECT_THROW(skein::read_black_box(other, "timeseries.csv", &f), std::runtime_error);
  std::filesystem::remove_all(dir);
}
