// A vehicle's promise about its own velocity, which lets a neighbour's safety filter bound
// it by how smooth its reference is instead of by everything the airframe could do in the
// sample's age (docs/avoidance.md, "Promises").
//
// A vehicle flying its plan publishes with every state a promise (B, A): for tau up to
// safety.intent_max_age_s after the state,
//     |v(t + tau) - v(t)| <= B + A tau                                        (1)
// (v the velocity the state reports). A receiver of the state tau old may then take the
// vehicle to be within
//     r = B tau + A tau^2 / 2   of   p(t) + v(t) tau,   its velocity within   B + A tau   (2)
// of v(t): the reach set of a vehicle that accelerates at A after a velocity doubt B,
// where the filter's own reach (safety.hpp) takes the airframe's alpha and no doubt. The
// vehicle makes (1) from what it flies:
//     B = 2 (max |v - v_ref| over the window + rate_margin_mps)
//     A = the largest acceleration of its reference over the horizon ahead + accel_margin_mps2
// since |v(t+tau) - v(t)| <= |v(t+tau) - v_ref(t+tau)| + |v_ref(t+tau) - v_ref(t)| +
// |v_ref(t) - v(t)|, and a reference it has not yet flown is known over its preview.
//
// The promise binds its publisher: every step it checks its velocity against (1) for every
// promise it published within intent_max_age_s. Once one fails it is broken: it publishes
// no promise, and until everything it promised before has expired it takes the whole of
// every constraint and judges every neighbour by its reach alone (safety.hpp), since a
// neighbour may be relying on what it broke.
//
// Frames and units: world frame, m/s and m/s^2; the step is the control period. Pure: no
// clock, no I/O.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "skein/control/plan_tube.hpp"  // WindowMax, steps_in

namespace skein {

struct MotionPromiseParams {
  double window_s = 2.0;            // the measured deviation's window
  double commit_s = 2.0;            // a promise binds this long (safety.intent_max_age_s)
  double rate_margin_mps = 0.05;    // added to the measured |v - v_ref| (safety.tube_rate_margin_mps)
  double accel_margin_mps2 = 0.2;   // added to the reference's acceleration
  double dt_s = 0.02;               // the control period
};

struct Promise {
  double dv_mps = 0.0;        // B; 0: no promise
  double dv_rate_mps2 = 0.0;  // A
  bool holds() const { return dv_mps > 0.0 || dv_rate_mps2 > 0.0; }
  double ball_m(double tau_s) const { return dv_mps * tau_s + 0.5 * dv_rate_mps2 * tau_s * tau_s; }  // r of (2)
  double doubt_mps(double tau_s) const { return dv_mps + dv_rate_mps2 * tau_s; }                     // (1)
};

class MotionPromise {
 public:
  MotionPromise() = default;
  explicit MotionPromise(const MotionPromiseParams& p);
  /// At the start of a step, with the velocity it now has: whether it is broken (a
  /// promise published within commit_s failed (1), and not all of those have expired).
  bool check(const Eigen::Vector3d& v_W);
  bool broken() const { return step_ < broken_until_; }
  /// At the end of the step: publishes the promise of the state it sends (v_W its
  /// velocity, deviation_mps |v - v_ref| now, ref_accel_mps2 the largest acceleration of its
  /// reference ahead), or none unless `flying_plan` and not broken.
  Promise step(const Eigen::Vector3d& v_W, double deviation_mps, double ref_accel_mps2, bool flying_plan);
  const Promise& last() const { return last_; }

 private:
  struct Made {
    Eigen::Vector3d v_W;
    Promise promise;
  };
  MotionPromiseParams p_;
  std::size_t commit_steps_ = 1;
  WindowMax deviations_;
  std::vector<Made> made_;          // one per step over commit_s, the newest (made i steps ago: i = 1) at head_ - 1
  std::size_t head_ = 0, filled_ = 0;
  std::int64_t step_ = 0;           // steps published so far
  std::int64_t last_promised_ = -1;  // the step of the newest promise made
  std::int64_t broken_until_ = 0;
  Promise last_;
};

}  // namespace skein
