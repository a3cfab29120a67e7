// `skein sweep SCENARIO`: the scenario flown in `skein sim` over a grid of network
// impairments (delay x jitter x loss x seeds, consensus on/off, delay compensation on/off),
// in parallel processes. Writes OUT/sweep.csv (one row per run) and OUT/index.html with
// degradation curves (median and worst over seeds, criteria drawn). docs/network.md.
// With `wire`, every grid point is also flown on real packets: a real-time distributed
// run (`skein run`) in a network namespace of the sweep's own, with skein-netem applying
// the point's impairment to every packet, one run at a time; the page draws the model's
// and the wire's curves of the same grid side by side.
#pragma once

#include <string>
#include <vector>

namespace skein::cli {

struct SweepOptions {
  std::string scenario;
  std::string out;  // default runs/sweep-<scenario name>
  std::vector<double> delay_ms{0.0}, jitter_ms{0.0}, loss{0.0};
  double mean_burst = 1.0;  // > 1: loss is bursty (Gilbert-Elliott) with this mean burst length
  std::vector<double> rate_kbps{0.0};  // the shared channel's rates (0: unlimited)
  double queue_kb = 64;                // its tail-drop queue
  bool multicast = false;              // one-to-many delivery (the model's network.delivery, skein run --multicast)
  int seeds = 3;
  int jobs = 2;
  std::vector<bool> consensus{true}, compensation{true};
  bool quiet = false;
  bool force = false;  // clear a previous sweep's (or run's) folder in out
  bool wire = false;
  std::string netns;  // wire: the namespace to create ("": skein-sweep-<pid>)
  int domain = -1;    // wire: the DDS domain (-1: 200 + pid % 30)
  int queue = -1;     // wire: skein-netem's netfilter queue (-1: 1000 + pid % 1000)
};

/// Exit status: 0 every run passed its criteria, 1 some failed, 2 bad input, 3 a run crashed,
/// 130 interrupted.
int run_sweep(const SweepOptions& o);

}  // namespace skein::cli
