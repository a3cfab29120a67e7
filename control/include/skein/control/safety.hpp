// The safety filter: the last layer between the formation controller and the inner loop.
// It changes the commanded acceleration as little as possible so that every pair keeps a
// barrier certificate (Wang, Ames & Egerstedt, IEEE T-RO 2017), robust to how old each
// neighbour's sample is. Derivation, the stated guarantee and its conditions:
// docs/avoidance.md, "The safety filter".
//
// Frames and units: world W (z up), metres, seconds. u is the commanded acceleration of
// the thrust, a_xy = (g + a_z) tau and a_z (attitude.hpp); what the vehicle flies is
// a = u + e, with e = d^ - (D/m) v the estimated disturbance less the drag.
//
// One pair, i the vehicle, j the neighbour, both predicted `lag` ahead (the attitude loop
// delivers a new command that late; each flies its present acceleration until then), j
// also over its sample's age along its velocity:
//   dp = p_i - p_j, d = |dp|, n = dp / d, d' = n . dv, vt^2 = |dv|^2 - d'^2
//   j's reachable set since its sample: a ball of radius r = alpha tau^2 / 2 whose
//   velocity is uncertain by sigma = alpha tau (tau = its staleness, the age beyond one
//   control period, capped at max_age_s), around its sample flown on at its velocity
//   delta = d - D - r                  D = radius_m + buffer_m
//   h = sqrt(2 A delta) + d' - sigma   A = the pair's braking: 2 alpha_b cooperating,
//                                      alpha_b when j is silent or does not filter
// h >= 0: at relative deceleration A the pair stops before D even if j's sample is as
// wrong as its age allows. Forward invariance, h' >= -gamma h^3 (Wang's class-K function:
// lax far from the boundary, firm near it), is linear in a_i - a_j:
//   h' = A d' / sqrt(2 A delta) + vt^2 / d + n . (a_i - a_j)
//   -n . (a_i - a_j) <= c = gamma h^3 + A d' / sqrt(2 A delta) + vt^2 / d
// i takes its share s of c (1/2 cooperating, the whole when j is silent, with a_j = 0):
//   -n . u_i <= s c + n . e_i
// Inside (delta <= 0) the constraint asks for the braking itself: -n . u_i <= -alpha_b - n . e.
//
// The QP: min |u - u^|^2 under every pair's half-space and the bound |u| <= alpha, one
// bound alpha = g tan(tilt limit) on every axis (the thrust range allows at least that
// vertically: SafetyBounds). Three variables and a handful of half-spaces: solved exactly
// by incremental projection (Seidel's recursion, 3-D -> plane -> line), with no allocation. Infeasible: the command that exceeds the worst half-space by the
// least (bisection on a common slack), counted as a fallback.
//
// Plans (plan_tube.hpp): a pair of vehicles that both hold their plans, whose slots stay
// apart over the controller's horizon by at least radius_m plus both tubes (1), cannot come
// closer than radius_m while each stays in its tube: the pair is exempt, no constraint.
// Promises (motion_promise.hpp): a neighbour that promises its motion is judged by the
// tighter of its reach (r, sigma above) and its promise's (r, sigma), by the promise alone
// beyond max_age_s. Who takes what of a constraint, whatever a stale sample says: a vehicle
// that broke a promise, the whole toward all, by reach; a settled holder (held its plan for
// intent_max_age_s) that promises, nothing toward a known neighbour off its plan and not in
// a fallback, half toward the rest; a settled holder that does not, half; any other, the
// whole toward holders and toward the unknown (its sample older than intent_max_age_s),
// half toward a neighbour it knows to be off its plan too.
//
// Deadlocks: a symmetric jam stalls at u = 0 with every constraint binding. In a jam (the
// filtered command keeps less than a fifth of the nominal one's way) the lower priority of
// a binding pair (the leader first, then the lower id) escapes vertically: it aims for a
// layer `layer_m` above the other (below when it is already lower) until the pair is apart
// horizontally or would be safe side by side, and the QP keeps that escape safe too.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "skein/control/motion_promise.hpp"  // Promise
#include "skein/link/messages.hpp"  // SafetyState

namespace skein {

struct SafetyParams {
  bool enabled = true;
  double radius_m = 1.0;         // the separation kept (D_s)
  double buffer_m = 0.15;        // added to it in the barrier: sampling, lag and noise
  double brake_fraction = 0.5;   // alpha_b = this * min(alpha_h, alpha_v): braking kept in reserve
  double gamma = 1.0;            // h' >= -gamma h^3, in s/m^2 (h in m/s)
  double max_age_s = 0.5;        // a neighbour's reachable set grows with its staleness up to this
  double forget_after_s = 2.0;   // a neighbour silent longer than this is no longer judged
  double range_m = 12.0;         // neighbours farther than this are not considered
  bool vertical_escape = true;
  double layer_m = 1.5;          // the escape's vertical separation
  bool intent = true;            // rely on the neighbours' plans (plan_tube.hpp)
  double intent_max_age_s = 2.0; // a plan is relied on while its sample is at most this old
  double tube_margin_m = 0.03;   // added to the measured tracking error in the published tube
  double tube_rate_margin_mps = 0.05;  // added to the measured rate of that error
  void validate() const;         // throws std::invalid_argument naming the key
};

/// What the airframe allows the filter: the bound on the thrust's world acceleration, the
/// inner loop's delay and the control period.
struct SafetyBounds {
  double accel_mps2 = 3.57;  // alpha = g tan(tilt limit), on every axis
  double lag_s = 0.09;       // the attitude loop's delay, 2 zeta / omega_n
  double period_s = 0.02;    // the control period: a sample this old is fresh
  double brake_mps2(const SafetyParams& p) const { return p.brake_fraction * accel_mps2; }  // alpha_b
};

/// One other vehicle as the filter sees it: its last sample and how old it is.
struct SafetyNeighbour {
  int id = -1;
  int priority = 0;              // lower is higher: the leader first, then by id
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();  // the acceleration it was flying
  double age_s = 0.0;            // of the sample, (k - step) dt
  bool cooperative = true;       // it filters too (and is heard): half of each constraint
  bool known = true;             // its sample is young enough (intent_max_age_s) to rely on what it says
  bool squeezed = false;         // its sample says its barriers were infeasible (a fallback)
  bool holds_plan = false;       // its sample publishes a tube, young enough to rely on
  // Both holding: their slots' least distance over the horizon, less both tubes (each at its
  // sample's age). At least radius_m: the pair is exempt.
  double plan_gap_m = 0.0;
  Promise promise;               // its motion promise, its sample young enough to rely on (none: 0)
};

/// The vehicle itself: now, and what it flies until the new command takes effect.
struct SafetySelf {
  int id = 0;
  int priority = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();  // the acceleration it is flying now
  Eigen::Vector3d offset_W = Eigen::Vector3d::Zero();  // e: flown = commanded + e
  bool holds_plan = false;       // it published a tube at its last step
  bool settled = false;          // and has held its plan for intent_max_age_s without a break
  bool promising = false;        // it published a motion promise at its last step (a slot crossing none)
  bool broken = false;           // it broke a motion promise not yet expired (motion_promise.hpp)
};

/// The filter's memory from one step to the next (part of the controller's state).
struct SafetyMemory {
  int escape_from = -1;       // escaping vertically from this vehicle (-1: not)
  double escape_z_m = 0.0;    // toward this altitude
};

/// One pair's barrier and i's half-space of it, -n . u <= b written a . u <= b.
struct PairBarrier {
  double h = 0.0;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  double b = 0.0;
  bool inside = false;       // delta <= 0
};
PairBarrier pair_barrier(const Eigen::Vector3d& dp, const Eigen::Vector3d& dv, double r_m, double sigma_mps,
                         double pair_brake_mps2, double share, const Eigen::Vector3d& offset_W,
                         const SafetyParams& p, double brake_mps2);

/// min |w - target|^2 subject to n_k . w <= b_k (k < m) and |w| <= radius. Returns false when
/// infeasible (w is then unchanged). Exact; no allocation.
struct HalfSpace {
  Eigen::Vector3d n;
  double b;
};
bool project_into(const HalfSpace* hs, int m, double radius, const Eigen::Vector3d& target, Eigen::Vector3d* w);

struct SafetyOutcome {
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();   // the command to fly, u
  Eigen::Vector3d change_mps2 = Eigen::Vector3d::Zero();  // u - u^
  SafetyState state = SafetyState::Idle;
  int binding = -1;          // the neighbour of the smallest barrier among those binding
  int considered = 0;        // neighbours within range and judged
  int exempt = 0;            // neighbours not judged: both hold plans whose tubes stay apart
  int deferred = 0;          // nor these: off their plans, they take the whole toward a settled holder
  bool escaping = false;
  double stalest_s = 0.0;    // the largest staleness among them
  bool beyond = false;       // one judged by its reach beyond max_age_s: outside the guarantee
};

class SafetyFilter {
 public:
  static constexpr int kMaxConstraints = 16;  // the nearest (smallest h) are kept
  // The vertical escape (see above) starts in a jam only: the nominal command asks for at
  // least kJamAsked_mps2 and the filtered one keeps less than kJamProgress of it along it.
  // It ends when the pair would be safe side by side: their barrier at one altitude at
  // least kClearBarrier_mps.
  static constexpr double kJamAsked_mps2 = 0.3;
  static constexpr double kJamProgress = 0.2;
  static constexpr double kClearBarrier_mps = 0.4;
  SafetyFilter(const SafetyParams& p, const SafetyBounds& b) : p_(p), b_(b) {}
  /// The command to fly instead of u_nominal. Const: the memory is the caller's.
  SafetyOutcome filter(const SafetySelf& self, const Eigen::Vector3d& u_nominal,
                       const std::vector<SafetyNeighbour>& others, SafetyMemory* memory) const;
  const SafetyParams& params() const { return p_; }
  const SafetyBounds& bounds() const { return b_; }

 private:
  SafetyParams p_;
  SafetyBounds b_;
};

}  // namespace skein
