// The shared channel (link/channel.hpp) against closed forms: airtime, back-to-back
// departures, tail drop at the queue's size, the carried rate under overload, and the
// mean wait of Poisson arrivals against Pollaczek-Khinchine's M/D/1 formula.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "skein/link/channel.hpp"

using skein::Channel;
using skein::ChannelConfig;

namespace {
ChannelConfig config(double kbps, double queue_bytes = 65536) {
  ChannelConfig c;
  c.rate_bps = kbps * 1000;
  c.queue_bytes = queue_bytes;
  return c;
}
}  // namespace

TEST(Channel, OneDatagramTakesItsAirtime) {
  Channel ch(config(1000));  // 1 Mbit/s: 1000 B take 8 ms
  const auto d = ch.offer(2.0, 1000);
  ASSERT_TRUE(d);
  EXPECT_NEAR(*d, 2.008, 1e-12);
  EXPECT_EQ(ch.backlog_bytes(2.004), 1000u);
  EXPECT_EQ(ch.backlog_bytes(2.008), 0u);
  EXPECT_NEAR(ch.counts().busy_s, 0.008, 1e-15);
}

TEST(Channel, ABurstLeavesBackToBack) {
  Channel ch(config(500));  // 500 B: 8 ms
  for (int k = 1; k <= 5; ++k) {
    const auto d = ch.offer(0.0, 500);
    ASSERT_TRUE(d);
    EXPECT_NEAR(*d, 0.008 * k, 1e-12) << k;
  }
  EXPECT_EQ(ch.backlog_bytes(0.0), 2500u);
  EXPECT_EQ(ch.backlog_bytes(0.0161), 1500u);  // two have left
}

TEST(Channel, SparseArrivalsDoNotWait) {
  Channel ch(config(1000));
  for (int k = 0; k < 10; ++k) {
    const double a = 0.1 * k;
    const auto d = ch.offer(a, 250);  // 2 ms each, 100 ms apart
    ASSERT_TRUE(d);
    EXPECT_NEAR(*d - a, 0.002, 1e-12);
  }
  EXPECT_EQ(ch.counts().dropped, 0);
}

TEST(Channel, TailDropsBeyondTheQueue) {
  Channel ch(config(1000, 10000));
  int carried = 0;
  for (int k = 0; k < 20; ++k) carried += ch.offer(0.0, 1000) ? 1 : 0;
  EXPECT_EQ(carried, 10);
  EXPECT_EQ(ch.counts().dropped, 10);
  EXPECT_EQ(ch.counts().dropped_bytes, 10000);
  EXPECT_EQ(ch.counts().peak_backlog_bytes, 10000u);
  // One datagram's airtime later there is room for exactly one more.
  EXPECT_TRUE(ch.offer(0.008, 1000));
  EXPECT_FALSE(ch.offer(0.008, 1000));
  // A dropped datagram takes no airtime: the last carried one leaves at 11 airtimes.
  EXPECT_NEAR(ch.counts().busy_s, 11 * 0.008, 1e-12);
}

TEST(Channel, OverloadIsCarriedAtTheRate) {
  // Offered at twice the rate for 10 s: the carried bytes are R T plus at most the queue.
  Channel ch(config(100, 8000));  // 100 kbit/s = 12.5 kB/s
  const double T = 10.0;
  for (double t = 0; t < T; t += 0.01) ch.offer(t, 250);  // 25 kB/s
  const double carried = static_cast<double>(ch.counts().carried_bytes);
  EXPECT_GE(carried, 12500 * T);
  EXPECT_LE(carried, 12500 * T + 8000 + 250);
  // What is not carried is dropped: the offered bytes less R T and the queue left at the end.
  const double expect_dropped = (static_cast<double>(ch.counts().offered_bytes) - 12500 * T - 8000) / 250;
  EXPECT_NEAR(static_cast<double>(ch.counts().dropped), expect_dropped, 2.0);
  EXPECT_EQ(ch.counts().offered, ch.counts().carried + ch.counts().dropped);
}

TEST(Channel, PoissonArrivalsWaitAsMD1) {
  // M/D/1: mean wait in queue W = rho s / (2 (1 - rho)) (Pollaczek-Khinchine, deterministic
  // service). 200 B at 160 kbit/s: s = 10 ms; lambda = 60/s: rho = 0.6, W = 7.5 ms.
  Channel ch(config(160, 1e9));
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> gap(60.0);
  double t = 0, wait = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    t += gap(rng);
    const auto d = ch.offer(t, 200);
    ASSERT_TRUE(d);
    wait += *d - t - 0.010;
  }
  EXPECT_NEAR(wait / n, 0.0075, 0.0075 * 0.05);
  // Utilisation: the busy time over the span is rho.
  EXPECT_NEAR(ch.counts().busy_s / t, 0.6, 0.01);
}

TEST(Channel, UnlimitedPassesEverythingAtOnce) {
  Channel ch(ChannelConfig{});
  for (int k = 0; k < 100; ++k) {
    const auto d = ch.offer(1.0, 60000);
    ASSERT_TRUE(d);
    EXPECT_EQ(*d, 1.0);
  }
  EXPECT_EQ(ch.counts().carried, 100);
}

TEST(Channel, ConfigRefusesWhatCannotWork) {
  EXPECT_THROW(config(-1).validate("x"), std::invalid_argument);
  EXPECT_THROW(config(100, 1000).validate("x"), std::invalid_argument);  // below one datagram
  ChannelConfig nan;
  nan.rate_bps = std::nan("");
  EXPECT_THROW(nan.validate("x"), std::invalid_argument);
  EXPECT_NO_THROW(config(500).validate("x"));
}
