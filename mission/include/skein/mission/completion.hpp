// Completing a scenario: the values a file may leave out derived from the ones it gives,
// then the whole checked. Every path that makes a scenario to fly ends here (the loader,
// and `skein sweep` for each variant it makes from one), so a derived value is always that
// of the scenario it belongs to. Derived, unless the file gives it:
//   altitude.initial_m                the leader's starting height
//   atmosphere.turbulence.height_m    that altitude (at least 1 m)
//   path.turn_radius_m                Scenario::derived_turn_radius_m(), and each turn
//                                     widened to what the vehicle can fly there in the wind
//                                     it meets (docs/feasibility.md)
//   vehicles[].position_m             a follower's slot of the initial pattern
// and always: the path's initial heading (the leader's yaw). Then Scenario::validate,
// the vehicles above the ground, a separation criterion that can pass, and check_feasible.
#pragma once

#include "skein/mission/scenario.hpp"

namespace skein {

/// Derives what sc->authored says was not written, then checks the result; throws
/// std::invalid_argument "key: why" naming the key to change. Idempotent.
void complete(Scenario* sc);

}  // namespace skein
