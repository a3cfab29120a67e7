// The feasibility rule: its force balance against the steady state of the nonlinear plant,
// and the refusals it makes (key, value and limit named).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "skein/mission/feasibility.hpp"
#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {

const char* kBase = R"(name: f
duration_s: 40
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
path: {waypoints_m: [[0, 0], [100, 0]], start_s: 1000}
)";

std::string error_of(const std::string& yaml) {
  try {
    config::parse_scenario(yaml, "f.yaml");
  } catch (const config::ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Feasibility, ForceBalanceMatchesThePlantHoldingStationInWind) {
  // Hovering in a steady wind W the vehicle leans into it until g tan(theta) = (D/m) W: the
  // balance the envelope is built on. The nonlinear plant, flown by the controllers, settles
  // there (1 % on tan theta).
  for (double W : {2.0, 5.0}) {
    skein::Scenario sc = config::parse_scenario(std::string(kBase) + "atmosphere: {wind_mps: [" + std::to_string(W) + ", 0, 0]}\ncontroller: {tilt_limit_deg: 40}\n", "f.yaml");
    skein::Vehicle v(sc, 0);
    for (std::int64_t k = 0; k <= 1500; ++k) {
      v.control(k, skein::Inbox{});
      v.advance();
    }
    const Eigen::Vector3d b3 = v.truth().q_WB.toRotationMatrix().col(2);
    const double tan_theta = std::hypot(b3.x(), b3.y()) / b3.z();
    const double k = sc.vehicle.linear_drag_kgps.x() / sc.vehicle.mass_kg;
    EXPECT_NEAR(tan_theta, k * W / sc.vehicle.gravity_mps2, 0.01 * k * W / sc.vehicle.gravity_mps2) << W;
    EXPECT_LT(v.truth().p_W.head<2>().norm(), 0.01) << "held station";
    // The envelope: the highest speed is the one whose airspeed uses the tilt left.
    const skein::FlightEnvelope e = skein::flight_envelope(sc);
    // The path flies downwind: the airspeed of the fastest leg is |v - W|.
    EXPECT_NEAR(k * std::abs(e.max_speed_mps - W) + sc.path.accel_mps2, e.available_accel_mps2, 1e-9);
    EXPECT_NEAR(e.design_wind_mps, W, 1e-12);
  }
}

TEST(Feasibility, RefusesWhatTheVehicleCannotFlyNamingTheKeyAndTheLimit) {
  const std::string fast = std::string(kBase).replace(std::string(kBase).find("start_s: 1000"), 13,
                                                      "start_s: 1, cruise_speed_mps: 8");
  std::string e = error_of(fast);
  EXPECT_NE(e.find("path.cruise_speed_mps: 8 m/s"), std::string::npos) << e;
  EXPECT_NE(e.find("at most 4.41 m/s"), std::string::npos) << e;
  e = error_of(std::string(kBase) + "atmosphere: {wind_mps: [3.54, 3.54, 0], gusts: {sigma_mps: 1.5}}\n");
  EXPECT_NE(e.find("path.accel_mps2"), std::string::npos) << e;
  e = error_of(std::string(kBase) + "atmosphere: {wind_mps: [3.54, 3.54, 0], gusts: {sigma_mps: 1.5}}\ncontroller: {tilt_limit_deg: 40}\n");
  EXPECT_EQ(e, "") << "a steeper tilt limit makes it flyable";
  const std::string far = std::string(kBase).replace(std::string(kBase).find("[[0, 0], [100, 0]]"), 18,
                                                     "[[40, 0], [100, 0]]");
  e = error_of(far);
  EXPECT_NE(e.find("starts 40 m from its first reference"), std::string::npos) << e;
  e = error_of(std::string(kBase).replace(std::string(kBase).find("[[0, 0], [100, 0]]"), 18,
                                          "[[0, 0], [100, 0, 1], [100, 100]]"));
  EXPECT_NE(e.find("path.turn_radius_m: a turn of 1 m"), std::string::npos) << e;
}

TEST(Feasibility, EachLegAndTurnIsJudgedInTheWindItMeets) {
  // The square_turns path (legs +x, +y, +x, -y) in a steady wind along +x: the +x legs fly
  // downwind, the others across it. Every turn meets the wind differently.
  auto with_wind = [](double W) {
    std::ifstream f(std::string(SKEIN_SOURCE_DIR) + "/scenarios/square_turns.yaml");
    std::stringstream y;
    for (std::string line; std::getline(f, line);)
      if (line.rfind("atmosphere", 0) != 0) y << line << "\n";
    y << "atmosphere: {wind_mps: [" << W << ", 0, 0]}\n";
    return y.str();
  };
  const skein::Scenario sc = config::parse_scenario(with_wind(3.0), "w.yaml");
  const skein::FlightEnvelope e = skein::flight_envelope(sc);
  const double k = sc.vehicle.linear_drag_kgps.x() / sc.vehicle.mass_kg;
  const double S = (e.available_accel_mps2 - sc.path.accel_mps2) / k;
  EXPECT_NEAR(e.max_speed_mps, std::sqrt(S * S - 9.0), 1e-9) << "the crosswind legs are the slowest";
  ASSERT_EQ(e.min_turn_radius_m.size(), 5u);
  double tightest = 1e9, widest = 0;
  for (size_t i = 1; i < 4; ++i) {
    tightest = std::min(tightest, e.min_turn_radius_m[i]);
    widest = std::max(widest, e.min_turn_radius_m[i]);
  }
  EXPECT_LT(tightest, 0.5 * widest) << "turns that meet the wind differently need different radii";
  // The old rule, a full headwind through every turn, asked 59 m of every turn and refused
  // this path. The plant flies it, within every criterion.
  const monitor::Summary s = sim::run(sc, nullptr);
  EXPECT_TRUE(s.pass) << s.to_text();
  // Beyond the rule (4 m/s is refused: the crosswind legs need more tilt than the limit
  // leaves), the plant flown anyway at 4.5 m/s on the same turns cannot hold the formation
  // through them: the turn criterion fails.
  EXPECT_NE(std::string(), [&] {
    try {
      config::parse_scenario(with_wind(4.0), "w.yaml");
    } catch (const config::ScenarioError& err) {
      return std::string(err.what());
    }
    return std::string();
  }()) << "4 m/s is refused";
  skein::Scenario beyond = sc;
  beyond.atmosphere.wind_W_mps = Eigen::Vector3d(4.5, 0, 0);
  const monitor::Summary b = sim::run(beyond, nullptr);
  EXPECT_FALSE(b.pass) << b.to_text();
  std::printf("turns at 3 m/s: %.1f, %.1f, %.1f m; flown at 4.5 m/s:\n%s", e.min_turn_radius_m[1], e.min_turn_radius_m[2],
              e.min_turn_radius_m[3], b.to_text().c_str());
}
