// A vehicle's commitment to its plan, which lets its neighbours' safety filters bound it by
// where it is meant to be instead of by everywhere it could have gone (docs/avoidance.md,
// "Plans").
//
// A vehicle holds its plan while it flies its slot (or, leading, its path) with no dodge or
// escape moving it off, and stays inside the tubes it published (its safety filter may act
// meanwhile: the promise is where it is). It then publishes a tube (c_m, c_mps): a neighbour
// that received it tau seconds after it was measured may take the vehicle's distance from its
// slot to be at most
//     eps(tau) = c_m + c_mps tau                                              (1)
// for tau up to safety.intent_max_age_s. The tube is what the formation affords the
// vehicle, or what it measured if that is more:
//     m     = max |e| over the last window + tube_margin_m
//     c_m   = max(m, b),   b = the budget: half the least slack of its slots' gaps to its
//                          neighbours' beyond radius_m over the horizon (0 when none)
//     c_mps = 0 where the budget holds it (a ceiling), else max |e'| over the window +
//             tube_rate_margin_mps, so that a smooth error that grows the way it grew
//             stays inside the tubes published before
// (e the formation error, e' its rate: velocity less the reference's). Two vehicles holding
// budget tubes have b_i + b_j <= gap - radius_m: exempt by construction, whatever their
// turns do to their errors below it.
//
// The vehicle checks its own promise every step: if its error now exceeds (1) of any tube it
// published within intent_max_age_s, it no longer holds its plan. A vehicle that does not
// hold its plan publishes (0, 0) and takes the whole of every constraint toward neighbours
// that hold theirs (they may be relying on it): safety.hpp.
//
// Frames and units: the error is a distance, metres; its rate m/s; the step is the control
// period. Pure: no clock, no I/O.
#pragma once

#include <cstddef>
#include <vector>

namespace skein {

/// The control steps in s seconds of period dt, at least one: a window's or a commitment's.
std::size_t steps_in(double s, double dt);

struct PlanTubeParams {
  double window_s = 2.0;               // the measured maxima's window
  double commit_s = 2.0;               // a published tube binds the vehicle this long (safety.intent_max_age_s)
  double margin_m = 0.03;              // added to the measured error (safety.tube_margin_m)
  double rate_margin_mps = 0.05;       // added to the measured rate (safety.tube_rate_margin_mps)
  double dt_s = 0.02;                  // the control period
};

struct Tube {
  double c_m = 0.0;    // 0: no plan to rely on
  double c_mps = 0.0;
  bool holds() const { return c_m > 0.0; }
  double at(double age_s) const { return c_m + c_mps * age_s; }  // (1)
};

/// The largest of the last n values pushed, in amortized constant time and no allocation
/// after construction (a monotonic queue over a ring).
class WindowMax {
 public:
  explicit WindowMax(std::size_t n = 1) : n_(n), ring_(n + 1) {}
  void push(double v);
  double max() const { return ring_[head_].value; }  // after at least one push

 private:
  struct Entry {
    std::size_t index;
    double value;
  };
  std::size_t n_, pushed_ = 0, head_ = 0, size_ = 0;
  std::vector<Entry> ring_;  // values decreasing from head_, size_ of them
};

class PlanTube {
 public:
  PlanTube() = default;
  explicit PlanTube(const PlanTubeParams& p);
  /// One control step: the formation error's norm and its rate's norm now, whether the
  /// vehicle flies its plan undisturbed, and its budget b (>= 0). Returns the tube to
  /// publish ((0, 0): none).
  Tube step(double error_m, double error_rate_mps, bool on_plan, double budget_m = 0.0);
  /// The last tube step() returned.
  const Tube& last() const { return last_; }
  /// It has held its plan for commit_s without a break (or since before the flight:
  /// settle()), so every tube a neighbour may still rely on says it holds.
  bool settled() const { return held_steps_ >= commit_steps_; }
  void settle() { held_steps_ = commit_steps_; }

 private:
  /// True while error_m lies inside every tube published within commit_s (1).
  bool inside_commitments(double error_m) const;
  PlanTubeParams p_;
  WindowMax errors_, rates_;          // over the window
  std::vector<Tube> published_;       // ring over commit_s, the newest at pub_head_ - 1
  std::size_t pub_head_ = 0, pub_filled_ = 0;
  WindowMax least_;                   // minus the least c_m published over commit_s (none: -inf)
  std::size_t commit_steps_ = 1, held_steps_ = 0;  // held without a break, up to commit_steps_
  Tube last_;
};

}  // namespace skein
