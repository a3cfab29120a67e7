// What a receiver measures of one incoming stream (one sender, one topic class), and the
// margin every age-based decision takes from it (docs/network.md, "The link estimator").
// A vehicle knows only what it measures: nothing here reads the scenario's network model.
//
// A sample of step s that the receiver first holds at its own step k has the latency
//   x = (k - s - 1) dt
// the steps beyond the step rule (a sample of step s is first usable at s + 1): 0 on an
// unimpaired link, the one-way delay quantized to steps on a slow one. Steps are counted on
// each process's own clock, so in real time x also holds the clock offset between the two
// processes (receiver minus sender): a margin taken from x covers both.
//
// Smoothed as TCP smooths its round-trip time (RFC 6298, gains 1/8 and 1/4):
//   first sample   mean = x, dev = |x| / 2
//   then           dev += (|x - mean| - dev) / 4,  mean += (x - mean) / 8
//   tolerance      T = max(0, mean + 4 dev)
// Ages of samples on the link are judged beyond T. With no impairment every x is 0, so T is
// exactly 0 and the decisions are those of an ideal link. Only newer samples than the last
// one seen are observed: a sample's age grows while it is held, and that is not the link's.
#pragma once

#include <cstdint>

namespace skein {

struct LinkEstimate {
  std::int64_t last_step = -1;  // the newest step seen on the link (-1: none yet)
  std::int64_t samples = 0;     // samples observed
  double mean_s = 0.0;          // smoothed latency beyond the step rule, s
  double dev_s = 0.0;           // smoothed mean deviation, s

  /// A sample of `step` held at the receiver's step `now_step` (control period dt_s).
  /// Returns whether it was new (newer than every sample seen before).
  bool observe(std::int64_t step, std::int64_t now_step, double dt_s);
  /// The margin ages are judged beyond: mean + 4 dev, at least 0.
  double tolerance_s() const;
};

}  // namespace skein
