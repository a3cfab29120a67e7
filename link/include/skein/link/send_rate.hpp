// A vehicle's state send period that follows the channel, in real time (docs/network.md,
// "A send rate that follows the channel"). Once a window (window_steps control steps) the
// vehicle looks at what it heard of its neighbours' states in that window: the fraction it
// lost (sequence gaps over what was sent; a send period is not a loss, the wire's
// sequence counts what was sent) and how much later than its best they came (QueueingDelay:
// a full queue delays before it drops, by up to its length's airtime), and sets the period
// it sends its own state at:
//
//   loss > high_loss or delay > high_delay_s      P <- min(max_steps, 2 P)     (the channel is full)
//   loss < low_loss and delay < low_delay_s       P <- max(base_steps, P - 1)  (room again)
//     for clear_windows windows in a row
//
// Multiplicative increase, additive decrease, as TCP's congestion window backwards: on a
// shared channel every vehicle that hears the loss backs off within a window, and the
// load comes back a step at a time. A window with nothing expected (no neighbour heard)
// changes nothing. base_steps is dds.state_period_steps, max_steps
// dds.max_state_period_steps; a vehicle that reads no state (a leader) measures nothing
// and keeps base_steps.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace skein {

struct SendRateParams {
  int base_steps = 1;
  int max_steps = 1;       // equal to base_steps: the period never changes
  int window_steps = 50;
  double high_loss = 0.05;
  double low_loss = 0.01;
  double high_delay_s = 0.1;
  double low_delay_s = 0.04;
  int clear_windows = 5;
};

/// How much later than their best the neighbours' states come: each new sample's age when
/// first seen (the receiver's step less the sample's, in seconds: a clock offset between
/// the two is in every age and cancels), the window's median less the least age of any
/// window so far. NaN for a window that saw nothing.
class QueueingDelay {
 public:
  void add(double age_s) { window_.push_back(age_s); }
  double end_window() {
    if (window_.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(window_.begin(), window_.end());
    best_ = std::min(best_, window_.front());
    const double median = window_[window_.size() / 2];
    window_.clear();
    return median - best_;
  }

 private:
  std::vector<double> window_;
  double best_ = std::numeric_limits<double>::infinity();
};

class SendRate {
 public:
  explicit SendRate(const SendRateParams& p) : p_(p), period_(p.base_steps) {}
  bool active() const { return p_.max_steps > p_.base_steps; }
  int period() const { return period_; }
  int changes() const { return changes_; }
  double last_loss() const { return last_loss_; }  // of the last window that heard anything
  double last_delay_s() const { return last_delay_s_; }
  std::int64_t window_steps() const { return p_.window_steps; }
  /// At the end of a window: the totals so far of the neighbours' states received and
  /// lost, and the window's queueing delay (QueueingDelay; NaN: none measured). Returns the
  /// period to send at from now on.
  int observe(std::int64_t received, std::int64_t lost, double delay_s = 0.0) {
    const std::int64_t got = received - received_, missed = lost - lost_;
    received_ = received;
    lost_ = lost;
    if (got + missed <= 0) return period_;
    const double loss = static_cast<double>(missed) / static_cast<double>(got + missed);
    const double delay = std::isfinite(delay_s) ? delay_s : 0.0;
    last_loss_ = loss;
    last_delay_s_ = delay;
    int next = period_;
    const bool full = loss > p_.high_loss || delay > p_.high_delay_s;
    const bool clear = loss < p_.low_loss && delay < p_.low_delay_s;
    if (full) {
      next = std::min(p_.max_steps, 2 * period_);
      clear_ = 0;
    } else if (clear && ++clear_ >= p_.clear_windows) {
      next = std::max(p_.base_steps, period_ - 1);
      clear_ = 0;
    } else if (!clear) {
      clear_ = 0;
    }
    if (next != period_) ++changes_;
    period_ = next;
    return period_;
  }

 private:
  SendRateParams p_;
  int period_;
  int changes_ = 0;
  int clear_ = 0;
  double last_loss_ = 0.0, last_delay_s_ = 0.0;
  std::int64_t received_ = 0, lost_ = 0;
};

}  // namespace skein
