// The value messages and the in-memory bus: a reference's sample for any step (held before
// its issue, read inside, extrapolated with its last velocity beyond the horizon), and the
// bus's rule that a step's samples are visible only after commit().
#include <gtest/gtest.h>

#include "skein/link/bus.hpp"
#include "skein/link/messages.hpp"

using namespace skein;

namespace {
FormationRefMsg reference() {
  FormationRefMsg r;
  r.follower_id = 2;
  r.leader_id = 0;
  r.issue_step = 100;
  r.dt_s = 0.02;
  for (int j = 0; j <= 4; ++j) {  // 5 samples: steps 100..104
    r.p_W.emplace_back(j, 10.0 * j, 5.0);
    r.v_W.emplace_back(1.0 + j, 0.5, -0.25);
  }
  return r;
}
VehicleStateMsg state(int id, std::int64_t k) {
  VehicleStateMsg m;
  m.vehicle_id = id;
  m.step = k;
  return m;
}
}  // namespace

TEST(FormationRefMsg, SampleExtrapolatesBeforeReadsInsideAndExtrapolatesBeyond) {
  const FormationRefMsg r = reference();
  Eigen::Vector3d p, v;
  r.sample(100, &p, &v);  // the issue step: the first sample
  EXPECT_EQ(p, Eigen::Vector3d(0, 0, 5));
  EXPECT_EQ(v, Eigen::Vector3d(1, 0.5, -0.25));
  r.sample(90, &p, &v);  // 10 steps before the issue step: p_0 - 10 dt v_0
  EXPECT_NEAR((p - Eigen::Vector3d(-10 * 0.02 * 1, -10 * 0.02 * 0.5, 5 + 10 * 0.02 * 0.25)).norm(), 0.0, 1e-12);
  EXPECT_EQ(v, Eigen::Vector3d(1, 0.5, -0.25));
  r.sample(103, &p, &v);  // inside: sample 3
  EXPECT_EQ(p, Eigen::Vector3d(3, 30, 5));
  EXPECT_EQ(v, Eigen::Vector3d(4, 0.5, -0.25));
  r.sample(104, &p, &v);  // the last one
  EXPECT_EQ(p, Eigen::Vector3d(4, 40, 5));
  r.sample(110, &p, &v);  // 6 steps past the last: p_last + 6 dt v_last
  EXPECT_NEAR((p - Eigen::Vector3d(4 + 6 * 0.02 * 5, 40 + 6 * 0.02 * 0.5, 5 - 6 * 0.02 * 0.25)).norm(), 0.0, 1e-12);
  EXPECT_EQ(v, Eigen::Vector3d(5, 0.5, -0.25));
}

TEST(InMemoryBus, SamplesOfAStepAreVisibleOnlyAfterCommit) {
  InMemoryBus bus;
  bus.publish(state(1, 0));
  bus.publish(state(2, 0));
  bus.publish(reference());
  EXPECT_TRUE(bus.inbox_for(1).states.empty()) << "nothing before commit";
  EXPECT_EQ(bus.inbox_for(2).reference, nullptr);
  bus.commit();
  const Inbox in1 = bus.inbox_for(1);
  ASSERT_EQ(in1.states.size(), 1u) << "every state but the vehicle's own";
  EXPECT_EQ(in1.states[0]->vehicle_id, 2);
  EXPECT_EQ(in1.reference, nullptr) << "no reference for follower 1";
  ASSERT_NE(bus.inbox_for(2).reference, nullptr);
  EXPECT_EQ(bus.inbox_for(2).reference->issue_step, 100);
  // Step 1 published: step 0 is still what is read until the next commit.
  bus.publish(state(2, 1));
  EXPECT_EQ(bus.inbox_for(1).states[0]->step, 0);
  bus.commit();
  EXPECT_EQ(bus.inbox_for(1).states[0]->step, 1);
  ASSERT_EQ(bus.states().size(), 2u);
  EXPECT_EQ(bus.states()[0].vehicle_id, 1) << "ordered by id";
  // A lost vehicle's state is gone; the reference it had delivered stays.
  bus.remove(2);
  EXPECT_TRUE(bus.inbox_for(1).states.empty());
  EXPECT_NE(bus.inbox_for(2).reference, nullptr);
}
