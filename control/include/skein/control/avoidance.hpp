// Collision avoidance between quadrotors from line of sight and relative motion (the
// study's Part II), horizontal plane, generalized to every pair. Derivation and case table:
// docs/avoidance.md.
//
// For vehicle i against j, in a frame translated to i (not rotated), world x/y:
//   r = p_j - p_i (LOS), rho = |r|, r^ = r / rho; V = v_i - v_j; V_c = V . r^ (> 0 closing)
//   lambda = atan2(r^ x V, r^ . V)          signed angle from the LOS to V
//   miss distance d_m = rho |sin lambda|,   time to closest approach t_ca = rho V_c / |V|^2
//   cone half-angle beta = asin(min(1, R_safe / rho))
// Stage 1, warning:  rho <= R_caution  and  V_c > 0  and  d_m < R_safe  (|lambda| < beta).
// Stage 2, command:  a = s m n^,  n^ = e3 x r^ (left of the LOS),
//   s = sign(r^ x V): push V out of the cone on the side it already leans to; a near
//       head-on encounter (|lambda| < tie_angle) turns right of the own LOS, s = -1;
//       s is chosen when the pair engages and kept for the encounter while V keeps to
//       that side or lies head-on; once V is known to be beyond the tie angle on the
//       other side (by more than asin(a_max age / |V|), what the other's velocity may
//       have changed since its sample), s is chosen again: pushed back across, the
//       vehicle went around the other's far side;
//   m = gain * V_c (tan beta_m - tan|lambda|)+ / t_go,  t_go = max((rho - R_safe) / V_c, t_min),
//       beta_m = asin(min(1, margin R_safe / rho)): the lateral velocity change that puts V
//       on the edge of a cone widened by `margin`, delivered before the safe radius is
//       reached; m = a_max inside the safe radius; m <= a_max = g tan(tilt limit).
// A warning latches: the pair stays "avoiding" (command from the widened cone, consensus
// scaled down) while it is closing within the caution radius, so the tracking loops cannot
// pull the vehicle back onto the collision course as soon as the warning clears.
// Both vehicles of a pair compute the same s (r and V both change sign), so their commands
// are opposite. Their views differ a little (each sees the other one sample late), which
// near the case boundaries could make them choose differently and dodge into each other
// (the mirror-image deadlock); so the lower id's choice stands and the higher id conforms:
// when the other vehicle reports avoiding this one with a command on the same side as this
// one's, the higher id flips its s. Threats are summed and the sum capped at a_max.
#pragma once

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "skein/link/messages.hpp"

namespace skein {

struct AvoidanceParams {
  bool enabled = false;
  double safe_radius_m = 1.0;
  double caution_radius_m = 3.0;
  double gain = 2.0;             // on the needed acceleration (> 1: the MPC resists the offset)
  double margin = 1.5;           // the command's cone uses margin * safe radius
  double min_time_to_go_s = 0.3; // t_min
  double consensus_scale = 0.0;  // the consensus gain is multiplied by this while avoiding
  double return_rate_per_s = 1.0;  // omega of the critically damped return of the dodge
  double tie_angle_rad = 10.0 * M_PI / 180.0;  // |lambda| below this: the head-on case
  double blind_after_s = 1.0;    // a nearby vehicle heard longer ago than this: a follower hovers
  void validate() const;         // throws std::invalid_argument naming the key
};

/// Stage 1: the geometry of one pair, seen from vehicle i.
struct Encounter {
  Eigen::Vector2d los_m = Eigen::Vector2d::Zero();        // r
  double range_m = 0.0;                                    // rho
  Eigen::Vector2d rel_vel_mps = Eigen::Vector2d::Zero();  // V
  double closing_mps = 0.0;                                // V_c
  double lambda_rad = 0.0;                                 // LOS to V, counterclockwise
  double miss_m = 0.0;                                     // d_m
  double time_to_closest_s = std::numeric_limits<double>::infinity();
  double cone_half_angle_rad = 0.0;                        // beta
  bool warning = false;
};
Encounter assess(const Eigen::Vector2d& p_i, const Eigen::Vector2d& v_i, const Eigen::Vector2d& p_j,
                 const Eigen::Vector2d& v_j, const AvoidanceParams& p);

/// The case of the table in docs/avoidance.md: the LOS quadrant (1..4, counterclockwise
/// from +x, a boundary belongs to the quadrant it opens), the side V lies on (+1 left of the
/// LOS, -1 right, 0 head-on within tie_angle) and the sign s of the command.
struct AvoidanceCase {
  int los_quadrant = 1;
  int side = 0;
  int sign = -1;
};
AvoidanceCase classify(const Encounter& e, const AvoidanceParams& p);

/// Stage 2: the avoidance acceleration of i against one threat it is avoiding, with sign s.
Eigen::Vector2d avoidance_accel(const Encounter& e, int sign, const AvoidanceParams& p, double a_max_mps2);

struct AvoidanceCommand {
  Eigen::Vector2d accel_mps2 = Eigen::Vector2d::Zero();  // world x, y; |.| <= a_max
  int against = -1;   // the most urgent threat (smallest time to closest approach), -1 none
  int threats = 0;
  double stalest_s = 0.0;  // the oldest sample among the threats engaged
};
/// The encounters a vehicle is in and the sides it chose: the avoider's memory from one
/// control step to the next (a value, part of the controller's state). Both lists keep
/// their capacity, so a step does not allocate once they have held every threat.
struct AvoidanceLatches {
  struct Latch {
    int id;
    int sign;
    bool conformed;  // the side is the lower id's (see above): it stands for the encounter
  };
  std::vector<Latch> latched;  // the encounters in progress and their chosen sides
  std::vector<Latch> next;     // scratch: this step's, built beside `latched`
  void reserve(std::size_t threats) {
    latched.reserve(threats);
    next.reserve(threats);
  }
};

/// One vehicle's avoidance against every other vehicle, with the latch per threat. Const:
/// the latches are the caller's.
class CollisionAvoider {
 public:
  explicit CollisionAvoider(const AvoidanceParams& p, double a_max_mps2) : p_(p), a_max_(a_max_mps2) {}
  /// The combined command at control step k. Others' positions are carried forward by their
  /// velocity over their sample's age ((k - step) dt: one control period in lockstep).
  /// A vehicle above or below counts only while the vertical gap, now and at the
  /// horizontal closest approach, is under the safe radius: the 3-D miss distance
  /// hypot(d_m, dz(t_ca)) < R_safe for a warning, |dz| < R_safe to stay engaged.
  AvoidanceCommand step(int self, const Eigen::Vector3d& p_i, const Eigen::Vector3d& v_i,
                        const std::vector<const VehicleStateMsg*>& others, std::int64_t k, double dt_s,
                        AvoidanceLatches* latches, bool propagate = true) const;
  const AvoidanceParams& params() const { return p_; }
  double max_accel_mps2() const { return a_max_; }

 private:
  AvoidanceParams p_;
  double a_max_;
};

}  // namespace skein
