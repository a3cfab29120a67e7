// A horizon carried as knots (controller.reference_knot_steps; docs/network.md, "Messages
// that cost what they carry"). Of the samples j = 0..N of a reference or a leader's
// trajectory (N a multiple of K), the knots j = 0, K, 2K, ..., N keep their position p and
// velocity v; the sample j = mK + r between knots m and m + 1 is the cubic Hermite
// interpolant at s = r / K over the knot interval h = K dt:
//   p(s) = h00(s) p_m + h10(s) h v_m + h01(s) p_m+1 + h11(s) h v_m+1
//   v(s) = (h00'(s) p_m + h10'(s) h v_m + h01'(s) p_m+1 + h11'(s) h v_m+1) / h
//   h00 = 2s^3 - 3s^2 + 1   h10 = s^3 - 2s^2 + s   h01 = -2s^3 + 3s^2   h11 = s^3 - s^2
// A cubic in time comes back exactly; a smooth one with a position error of order
// h^4 max|p''''| / 384. The formation's tangents interpolate linearly and are renormalised.
// The leader flies and publishes the expanded horizon (through_knots), so every transport,
// the in-memory bus as DDS, delivers the same values; only the wire carries the knots.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "skein/control/formation_reference.hpp"
#include "skein/link/messages.hpp"

namespace skein {

/// The knots of a horizon of `samples` (j = 0..samples - 1) at every `knot_steps`: how many
/// there are, or 0 when samples - 1 is not a multiple of knot_steps.
int knot_count(int samples, int knot_steps);

/// Fills the samples between the knots of a dense horizon in place: *p and *v hold
/// (knots - 1) K + 1 samples of dt_s whose knots (j = 0, K, 2K, ...) are set; every other
/// sample is made from the two knots around it. The knots are left as they are.
void fill_between_knots(int knot_steps, double dt_s, std::vector<Eigen::Vector3d>* p, std::vector<Eigen::Vector3d>* v);
/// The same for tangents (unit 2-vectors): linear between the knots, renormalised.
void fill_tangents_between_knots(int knot_steps, std::vector<Eigen::Vector2d>* t);

/// The message as its receivers will hold it: the samples between its knots made from
/// them. Knots are fixed points, so through_knots twice is through_knots once.
void through_knots(int knot_steps, FormationRefMsg* m);
void through_knots(int knot_steps, LeaderTrajectoryMsg* m);

}  // namespace skein
