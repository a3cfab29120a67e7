// The relay's gathering rule (link/gathering.hpp): a batch closes when every live vehicle of
// the set has a state waiting, or when the oldest waiting state has waited the window; a
// vehicle silent beyond the live time is not waited for; nothing is due while nothing waits.
#include <gtest/gtest.h>

#include <stdexcept>

#include "skein/link/gathering.hpp"

using skein::Gathering;
using skein::GatherRule;

namespace {
constexpr std::int64_t kMs = 1'000'000;
GatherRule rule() {
  GatherRule r;
  r.window_ns = 10 * kMs;
  r.live_ns = 200 * kMs;
  return r;
}
}  // namespace

TEST(Gathering, ClosesWhenEveryLiveVehicleIsIn) {
  Gathering g({1, 2, 3}, rule());
  EXPECT_FALSE(g.due(0));
  EXPECT_EQ(g.window_closes_ns(), INT64_MAX);
  // Nobody heard yet: nobody is live, so the first state alone would be a whole batch.
  g.arrived(1, 0);
  EXPECT_TRUE(g.due(0));
  g.published(0);
  // Every vehicle heard once: from now on each is waited for.
  g.arrived(2, 1 * kMs);
  g.arrived(3, 1 * kMs);
  g.published(1 * kMs);
  g.arrived(3, 20 * kMs);
  g.arrived(1, 21 * kMs);
  EXPECT_FALSE(g.due(22 * kMs));
  EXPECT_EQ(g.waiting(), 2);
  g.arrived(2, 23 * kMs);
  EXPECT_TRUE(g.due(23 * kMs));
  g.published(23 * kMs);
  EXPECT_EQ(g.waiting(), 0);
  EXPECT_FALSE(g.due(23 * kMs));
  EXPECT_EQ(g.closed_complete(), 3);
  EXPECT_EQ(g.closed_by_window(), 0);
}

TEST(Gathering, TheWindowBoundsTheWaitForALateVehicle) {
  Gathering g({1, 2}, rule());
  g.arrived(1, 0);
  g.arrived(2, 0);
  g.published(0);
  g.arrived(1, 20 * kMs);
  EXPECT_EQ(g.window_closes_ns(), 30 * kMs);
  EXPECT_FALSE(g.due(29 * kMs));
  EXPECT_TRUE(g.due(30 * kMs));
  g.published(30 * kMs);
  EXPECT_EQ(g.closed_by_window(), 1);
  // A second state of the same vehicle in one batch counts it once; the window runs from
  // the oldest.
  g.arrived(1, 40 * kMs);
  g.arrived(1, 45 * kMs);
  EXPECT_EQ(g.waiting(), 1);
  EXPECT_EQ(g.window_closes_ns(), 50 * kMs);
}

TEST(Gathering, ASilentVehicleIsNotWaitedForBeyondTheLiveTime) {
  Gathering g({1, 2}, rule());
  g.arrived(1, 0);
  g.arrived(2, 0);
  g.published(0);
  // Vehicle 2 falls silent; 201 ms after it was last heard, 1 alone closes a batch.
  g.arrived(1, 195 * kMs);
  EXPECT_FALSE(g.due(200 * kMs));
  g.published(205 * kMs);  // by the window
  g.arrived(1, 215 * kMs);
  EXPECT_TRUE(g.due(215 * kMs));
}

TEST(Gathering, IdsOutsideTheSetAreIgnoredAndADuplicateIsRefused) {
  Gathering g({4, 2}, rule());
  g.arrived(9, 0);
  EXPECT_EQ(g.waiting(), 0);
  EXPECT_FALSE(g.due(100 * kMs));
  EXPECT_THROW(Gathering({1, 2, 1}, rule()), std::invalid_argument);
  GatherRule bad = rule();
  bad.window_ns = 0;
  EXPECT_THROW(Gathering({1}, bad), std::invalid_argument);
}
