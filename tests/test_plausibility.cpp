// Plausibility (mission/plausibility.hpp): nothing a real flight sends fails it (every state
// and reference of every shipped scenario, flown in one process), and a stranger's forged
// samples do: a far-future step, a position or speed no vehicle of the mission can have, a
// horizon whose positions do not follow its velocities. A state 3 m off its true place is
// plausible: only binding samples to their writers can refuse that.
#include <filesystem>
#include <map>
#include <memory>

#include <gtest/gtest.h>

#include "skein/link/bus.hpp"
#include "skein/mission/plausibility.hpp"
#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"

using namespace skein;

TEST(Plausibility, EveryMessageOfEveryShippedFlightPasses) {
  int scenarios = 0;
  long messages = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(SKEIN_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    const skein::Scenario sc = config::load_scenario(e.path().string());
    const skein::Plausibility p = skein::Plausibility::of(sc);
    auto shared = std::make_shared<const skein::FormationController>(sc);
    std::map<int, std::unique_ptr<skein::Vehicle>> vs;
    for (const auto& v : sc.vehicles) vs.emplace(v.id, std::make_unique<skein::Vehicle>(sc, v.id, shared));
    skein::InMemoryBus bus;
    for (std::int64_t k = 0; k <= sc.steps(); ++k) {
      for (auto& [id, v] : vs) {
        const skein::VehicleStateMsg& m = v->control(k, bus.inbox_for(id));
        ASSERT_STREQ(p.check(m, k), "") << e.path().filename() << " vehicle " << id << " step " << k;
        bus.publish(m);
        for (const auto& r : v->references()) {
          ASSERT_STREQ(p.check(r, k), "") << e.path().filename() << " reference for " << r.follower_id << " step " << k;
          bus.publish(r);
        }
        messages += 1 + static_cast<long>(v->references().size());
      }
      bus.commit();
      for (auto& [id, v] : vs) v->advance();
    }
    ++scenarios;
  }
  EXPECT_GE(scenarios, 30);
  std::printf("%d scenarios, %ld messages, all plausible\n", scenarios, messages);
}

TEST(Plausibility, ForgedSamplesAreRefusedWithTheirReason) {
  const skein::Scenario sc = config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/square_straight.yaml");
  const skein::Plausibility p = skein::Plausibility::of(sc);
  skein::Vehicle leader(sc, 0), follower(sc, 2);
  skein::InMemoryBus bus;
  const skein::VehicleStateMsg real = follower.control(0, bus.inbox_for(2));
  leader.control(0, bus.inbox_for(0));
  ASSERT_FALSE(leader.references().empty());
  const skein::FormationRefMsg ref = leader.references().front();
  const std::int64_t k = 100;
  skein::VehicleStateMsg m = real;
  m.step = k + 1000000000000LL;
  EXPECT_STREQ(p.check(m, k), "step from the future");
  m = real;
  m.step = k + 1;  // a peer a step ahead is normal
  EXPECT_STREQ(p.check(m, k), "");
  m.p_W.x() = 1e6;
  EXPECT_STREQ(p.check(m, k), "position outside the mission's bounds");
  m = real;
  m.truth_p_W.z() = -50.0;
  EXPECT_STREQ(p.check(m, k), "position outside the mission's bounds");
  m = real;
  m.v_W.y() = 200.0;
  EXPECT_STREQ(p.check(m, k), "speed beyond the vehicle's");
  m = real;
  m.p_W.y() += 3.0;  // 3 m off: plausible, and only a writer binding can tell
  m.truth_p_W.y() += 3.0;
  EXPECT_STREQ(p.check(m, k), "");
  skein::FormationRefMsg r = ref;
  r.issue_step = k + 1000000000000LL;
  EXPECT_STREQ(p.check(r, k), "step from the future");
  r = ref;
  r.p_W[r.p_W.size() / 2].x() += 5.0;  // a jump its velocities do not explain
  EXPECT_STREQ(p.check(r, k), "horizon inconsistent with its velocities");
  r = ref;
  r.v_W.pop_back();
  EXPECT_STREQ(p.check(r, k), "horizon inconsistent with its velocities");
}
