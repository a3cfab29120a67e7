// The network impairment model against its definition: loss rates within binomial
// tolerance, the Gilbert-Elliott chain's stationary loss and mean burst length, delays
// quantized to steps, FIFO order without reordering, partitions, and fates that do not
// depend on the order in which they are asked.
#include <cmath>

#include <gtest/gtest.h>

#include "skein/link/network.hpp"
#include "skein/link/send_rate.hpp"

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

// Send periods in the model (skein sim, lockstep): only steps 0, P, 2P, ... are sent, each
// class with its own period; nothing else is read.
TEST(Network, SendPeriodsSendEveryPthStepOnly) {
  NetworkParams p;
  Traffic t;
  t.state_period_steps = 4;
  t.reference_period_steps = 10;
  Network n(p, kDt, t);
  EXPECT_TRUE(n.active());
  for (std::int64_t s = 0; s < 100; ++s) {
    EXPECT_EQ(n.visible_step(1, 2, TopicClass::States, s), s % 4 == 0 ? s + 1 : -1) << s;
    EXPECT_EQ(n.visible_step(0, 2, TopicClass::References, s), s % 10 == 0 ? s + 1 : -1) << s;
  }
  EXPECT_EQ(n.newest_visible(1, 2, TopicClass::States, 7), 4);
  EXPECT_FALSE(Network(p, kDt, Traffic{}).active());
  t.drop_unsent = false;  // real time: the outbox holds back, the model reads what comes
  EXPECT_FALSE(Network(p, kDt, t).active());
}

namespace {
/// Three vehicles that read each other's states; 0 leads and sends one trajectory to 1, 2.
Traffic three(std::size_t state_bytes, std::size_t reference_bytes) {
  Traffic t;
  t.states = {{0, {1, 2}}, {1, {0, 2}}, {2, {0, 1}}};
  t.followers = {1, 2};
  t.trajectory = true;
  t.state_bytes = state_bytes;
  t.reference_bytes = reference_bytes;
  return t;
}
}  // namespace

// The shared channel: every datagram of a step queues behind the ones before it, in vehicle
// order, a state before the references. With each airtime one control period (1250 B at
// 500 kbit/s, 20 ms), the k-th datagram of step 0 leaves at k dt and is read at step k.
// Multicast: 3 states then one trajectory. Unicast: each state once per reader and once for
// the monitor (9), then the trajectory per follower and for the monitor (3).
TEST(Network, TheChannelQueuesEachStepsDatagramsInOrder) {
  NetworkParams p;
  p.channel.rate_bps = 500e3;
  p.channel.queue_bytes = 1e6;
  p.multicast = true;
  {
    Network n(p, kDt, three(1250, 1250));
    EXPECT_EQ(n.visible_step(0, 1, TopicClass::States, 0), 1);
    EXPECT_EQ(n.visible_step(0, 2, TopicClass::States, 0), 1);  // the same datagram
    EXPECT_EQ(n.visible_step(1, 0, TopicClass::States, 0), 2);
    EXPECT_EQ(n.visible_step(2, 1, TopicClass::States, 0), 3);
    EXPECT_EQ(n.visible_step(0, 1, TopicClass::References, 0), 4);
    EXPECT_EQ(n.visible_step(0, 2, TopicClass::References, 0), 4);
  }
  p.multicast = false;
  {
    Network n(p, kDt, three(1250, 1250));
    EXPECT_EQ(n.visible_step(0, 1, TopicClass::States, 0), 1);
    EXPECT_EQ(n.visible_step(0, 2, TopicClass::States, 0), 2);  // then the monitor's copy (3)
    EXPECT_EQ(n.visible_step(1, 0, TopicClass::States, 0), 4);
    EXPECT_EQ(n.visible_step(2, 1, TopicClass::States, 0), 8);
    EXPECT_EQ(n.visible_step(0, 1, TopicClass::References, 0), 10);
    EXPECT_EQ(n.visible_step(0, 2, TopicClass::References, 0), 11);  // then the monitor's (12)
    // Step 1's first datagram arrives at 20 ms behind the 11 ms-long backlog of step 0.
    EXPECT_EQ(n.visible_step(0, 1, TopicClass::States, 1), 1 + 12);
  }
}

// The channel is offered what the send periods send, in real time as in the model: states
// every 4th step, the trajectory every 10th.
TEST(Network, TheChannelCarriesWhatThePeriodsSend) {
  NetworkParams p;
  p.channel.rate_bps = 1e6;
  p.multicast = true;
  for (bool held_back : {true, false}) {
    Traffic t = three(300, 1000);
    t.state_period_steps = 4;
    t.reference_period_steps = 10;
    t.drop_unsent = held_back;
    Network n(p, kDt, t);
    const ChannelCounts& c = *n.channel_counts(99);  // steps 0..99
    EXPECT_EQ(c.offered, 3 * 25 + 10);
    EXPECT_EQ(c.offered_bytes, 3 * 25 * 300 + 10 * 1000);
    EXPECT_EQ(n.visible_step(1, 0, TopicClass::States, 5), held_back ? -1 : 6);
  }
}

// What the traffic offers in closed form is what the channel is offered, step by step, for
// every delivery and reference kind, with and without send periods; the steady rate is its
// limit: (3 states x 3 copies x 300 B / 4 + 3 copies x 1000 B / 10) per 20 ms under unicast.
TEST(Network, TheOfferedBytesInClosedFormAreTheChannels) {
  for (bool multicast : {false, true})
    for (bool trajectory : {false, true})
      for (int periods : {1, 0}) {
        NetworkParams p;
        p.channel.rate_bps = 1e9;
        p.multicast = multicast;
        Traffic t = three(300, 1000);
        t.trajectory = trajectory;
        t.monitors = 1;
        t.state_period_steps = periods ? 1 : 4;
        t.reference_period_steps = periods ? 1 : 10;
        Network n(p, kDt, t);
        for (std::int64_t last : {0, 7, 99})
          EXPECT_EQ(t.offered_bytes(last, multicast), n.channel_counts(last)->offered_bytes)
              << multicast << trajectory << periods << " " << last;
      }
  Traffic t = three(300, 1000);
  t.state_period_steps = 4;
  t.reference_period_steps = 10;
  EXPECT_DOUBLE_EQ(t.offered_kbit_per_s(kDt, false), 8e-3 * (3 * 3 * 300 / 4.0 + 3 * 1000 / 10.0) / kDt);
  EXPECT_DOUBLE_EQ(t.offered_kbit_per_s(kDt, true), 8e-3 * (3 * 300 / 4.0 + 1000 / 10.0) / kDt);
}

// Overloaded, the channel carries R T / L and the tail-drop queue the rest: 4 datagrams of
// 1000 B a step offered at 20 ms steps (1.6 Mbit/s) to 500 kbit/s with a 16 kB queue carry
// 1.25 a step, and the queue holds 16 datagrams when the flight ends.
TEST(Network, AnOverloadedChannelCarriesItsRateAndDropsTheRest) {
  NetworkParams p;
  p.channel.rate_bps = 500e3;
  p.channel.queue_bytes = 16000;
  p.multicast = true;
  p.all.delay_s = 0.02;
  const std::int64_t steps = 2000;
  Traffic t = three(1000, 1000);
  Network n(p, kDt, t);
  std::int64_t carried = 0, offered = 0;
  for (std::int64_t s = 0; s < steps; ++s) {
    for (int from : {0, 1, 2}) carried += n.visible_step(from, from == 0 ? 1 : 0, TopicClass::States, s) >= 0;
    carried += n.visible_step(0, 1, TopicClass::References, s) >= 0;
    offered += 4;
  }
  const double capacity = 500e3 * kDt * static_cast<double>(steps) / 8000.0;  // 2500 datagrams
  EXPECT_NEAR(static_cast<double>(carried), capacity + 16, 2.0);
  EXPECT_GT(offered - carried, 5400);
  // What is carried waits up to the queue's airtime, 256 ms, plus the link's 20 ms.
  EXPECT_LE(n.visible_step(0, 1, TopicClass::References, steps - 1), steps - 1 + 14);
  EXPECT_LE(p.max_delay_s(), 0.02 + 0.256 + 1e-12);
}

// The state send period follows the loss: doubled in a window that lost more than 5 %,
// up to the maximum; shortened by one step after five clear windows in a row, down to the
// base; a window of middling loss or of nothing heard changes nothing.
TEST(SendRate, DoublesOnLossAndComesBackAStepAtATime) {
  SendRateParams p;
  p.base_steps = 1;
  p.max_steps = 6;
  SendRate r(p);
  ASSERT_TRUE(r.active());
  std::int64_t got = 0, lost = 0;
  const auto window = [&](std::int64_t g, std::int64_t l) {
    got += g;
    lost += l;
    return r.observe(got, lost);
  };
  EXPECT_EQ(window(100, 0), 1);
  EXPECT_EQ(window(90, 10), 2);   // 10 % lost
  EXPECT_EQ(window(90, 10), 4);
  EXPECT_EQ(window(90, 10), 6);   // the maximum, not 8
  EXPECT_EQ(window(90, 10), 6);
  EXPECT_EQ(window(97, 3), 6);    // 3 %: neither full nor clear
  for (int i = 0; i < 4; ++i) EXPECT_EQ(window(100, 0), 6) << i;
  EXPECT_EQ(window(100, 0), 5);   // the fifth clear window in a row
  EXPECT_EQ(window(0, 0), 5);     // nothing heard
  for (int i = 0; i < 4; ++i) window(100, 0);
  EXPECT_EQ(window(100, 0), 4);
  EXPECT_EQ(r.changes(), 5);
  for (int i = 0; i < 40; ++i) window(100, 0);
  EXPECT_EQ(r.period(), 1);       // the base, not below
  EXPECT_FALSE(SendRate(SendRateParams{}).active());
}

// A queue that fills delays before it drops: a window whose states came 150 ms later than
// the best so far doubles the period as a loss would; 30 ms later is clear.
TEST(SendRate, AGrowingQueueingDelayIsCongestionToo) {
  SendRateParams p;
  p.max_steps = 8;
  SendRate r(p);
  QueueingDelay q;
  EXPECT_TRUE(std::isnan(q.end_window()));
  for (double age : {0.04, 0.02, 0.03}) q.add(age);
  EXPECT_DOUBLE_EQ(q.end_window(), 0.03 - 0.02);  // the median less the best
  EXPECT_EQ(r.observe(100, 0, 0.01), 1);
  for (double age : {0.17, 0.2, 0.15}) q.add(age);
  const double late = q.end_window();
  EXPECT_NEAR(late, 0.17 - 0.02, 1e-12);
  EXPECT_EQ(r.observe(200, 0, late), 2);  // nothing lost, but 150 ms late
  EXPECT_EQ(r.observe(300, 0, 0.03), 2);
  EXPECT_NEAR(r.last_delay_s(), 0.03, 1e-12);
  for (int i = 0; i < 4; ++i) r.observe(400 + 100 * i, 0, 0.03);
  EXPECT_EQ(r.period(), 1);  // five clear windows
}
