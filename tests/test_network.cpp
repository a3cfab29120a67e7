// The network impairment model against its definition: loss rates within binomial
// tolerance, the Gilbert-Elliott chain's stationary loss and mean burst length, delays
// quantized to steps, FIFO order without reordering, partitions, and fates that do not
// depend on the order in which they are asked.
#include <cmath>

#include <gtest/gtest.h>

#include "skein/link/network.hpp"

using namespace skein;

namespace {
constexpr double kDt = 0.02;
constexpr std::int64_t kN = 200000;
}  // namespace

TEST(Network, IndependentLossHasItsRate) {
  NetworkParams p;
  p.all.loss = 0.2;
  Network n(p, kDt);
  std::int64_t lost = 0;
  for (std::int64_t s = 0; s < kN; ++s) lost += n.visible_step(1, 2, TopicClass::States, s) < 0;
  const double se = std::sqrt(0.2 * 0.8 / kN);  // binomial standard error
  EXPECT_NEAR(static_cast<double>(lost) / kN, 0.2, 4 * se);
}

TEST(Network, GilbertElliottHasItsStationaryLossAndMeanBurst) {
  NetworkParams p;
  p.all.bursty = true;
  p.all.p_bad_to_good = 1.0 / 5.0;                   // mean burst 5 samples
  p.all.p_good_to_bad = 0.3 * p.all.p_bad_to_good / 0.7;  // 30 % lost
  EXPECT_NEAR(p.all.mean_loss(), 0.3, 1e-12);
  Network n(p, kDt);
  std::int64_t lost = 0, bursts = 0;
  bool prev = false;
  for (std::int64_t s = 0; s < kN; ++s) {
    const bool l = n.visible_step(3, 1, TopicClass::References, s) < 0;
    lost += l;
    bursts += l && !prev;
    prev = l;
  }
  // Bursts are correlated: the loss rate's standard error grows by sqrt((1 + r) / (1 - r)),
  // r = 1 - p_gb - p_bg the chain's correlation; 5 standard errors.
  const double r = 1.0 - p.all.p_good_to_bad - p.all.p_bad_to_good;
  const double se = std::sqrt(0.3 * 0.7 / kN * (1 + r) / (1 - r));
  EXPECT_NEAR(static_cast<double>(lost) / kN, 0.3, 5 * se);
  EXPECT_NEAR(static_cast<double>(lost) / static_cast<double>(bursts), 5.0, 0.15);
}

TEST(Network, DelaysAreQuantizedToStepsAndFifoWithoutReordering) {
  NetworkParams p;
  p.all.delay_s = 0.1;   // 5 steps
  p.all.jitter_s = 0.05;
  Network fifo(p, kDt);
  p.all.reorder = true;
  Network any(p, kDt);
  std::int64_t last = -1, inversions = 0;
  double sum = 0;
  for (std::int64_t s = 0; s < 20000; ++s) {
    const std::int64_t v = fifo.visible_step(0, 1, TopicClass::States, s);
    ASSERT_GE(v, last) << "FIFO";
    ASSERT_GE(v, s + 3) << "at least ceil(0.05 / 0.02) steps";
    last = v;
    const std::int64_t w = any.visible_step(0, 1, TopicClass::States, s);
    ASSERT_GE(w, s + 3);
    ASSERT_LE(w, s + 8) << "at most ceil(0.15 / 0.02)";
    if (s > 0 && w < any.visible_step(0, 1, TopicClass::States, s - 1)) ++inversions;
    sum += static_cast<double>(w - s);
  }
  EXPECT_GT(inversions, 100) << "with reordering, samples overtake each other";
  // Uniform jitter: E[ceil((0.1 + 0.05 x) / 0.02)] = 5.5 steps.
  EXPECT_NEAR(sum / 20000, 5.5, 0.05);
  // The receiver reads the newest delivered sample: at k, the newest s with v(s) <= k.
  for (std::int64_t k = 10; k < 200; ++k) {
    const std::int64_t s = any.newest_visible(0, 1, TopicClass::States, k);
    ASSERT_GE(s, 0);
    ASSERT_LE(any.visible_step(0, 1, TopicClass::States, s), k);
    for (std::int64_t t = s + 1; t < k; ++t) ASSERT_GT(any.visible_step(0, 1, TopicClass::States, t), k);
  }
}

TEST(Network, PartitionsCutBothWaysOnlyInsideTheirWindow) {
  NetworkParams p;
  p.partitions.push_back(Partition{1.0, 2.0, {1, 2}, {3}});
  Network n(p, kDt);
  for (std::int64_t s = 0; s < 150; ++s) {
    const bool in = s >= 50 && s < 100;
    EXPECT_EQ(n.visible_step(1, 3, TopicClass::States, s) < 0, in) << s;
    EXPECT_EQ(n.visible_step(3, 2, TopicClass::References, s) < 0, in) << s;
    EXPECT_EQ(n.visible_step(1, 2, TopicClass::States, s), s + 1) << "inside a group: untouched";
  }
  // During the cut the receiver keeps the last sample it got.
  EXPECT_EQ(n.newest_visible(1, 3, TopicClass::States, 80), 49);
}

TEST(Network, FatesDoNotDependOnTheOrderTheyAreAsked) {
  NetworkParams p;
  p.all.delay_s = 0.2;
  p.all.jitter_s = 0.02;
  p.all.bursty = true;
  p.all.p_good_to_bad = 0.05;
  p.all.p_bad_to_good = 0.3;
  p.seed = 7;
  Network a(p, kDt), b(p, kDt);
  for (std::int64_t s = 0; s < 500; ++s) (void)a.visible_step(2, 1, TopicClass::States, s);
  for (std::int64_t s = 499; s >= 0; --s) (void)b.visible_step(1, 2, TopicClass::States, s);
  for (std::int64_t s = 0; s < 500; ++s)
    ASSERT_EQ(a.visible_step(1, 2, TopicClass::States, s), b.visible_step(1, 2, TopicClass::States, s));
  p.seed = 8;
  Network c(p, kDt);
  int differ = 0;
  for (std::int64_t s = 0; s < 500; ++s)
    differ += a.visible_step(2, 1, TopicClass::States, s) != c.visible_step(2, 1, TopicClass::States, s);
  EXPECT_GT(differ, 50) << "the seed matters";
}

TEST(Network, ALinkRuleOverridesTheDefaultsForItsLinksAndClasses) {
  NetworkParams p;
  p.all.delay_s = 0.1;
  LinkRule r;
  r.from = {0};
  r.classes = {TopicClass::References};
  r.impairment.delay_s = 0.5;
  p.links.push_back(r);
  EXPECT_EQ(p.impairment(0, 1, TopicClass::References).delay_s, 0.5);
  EXPECT_EQ(p.impairment(0, 1, TopicClass::States).delay_s, 0.1);
  EXPECT_EQ(p.impairment(2, 1, TopicClass::References).delay_s, 0.1);
  Network n(p, kDt);
  EXPECT_EQ(n.window(), 26);
  EXPECT_EQ(n.visible_step(0, 1, TopicClass::References, 10), 35);
}
