// Plausibility of what another process sent (docs/security.md): a buggy or compromised
// member of the swarm can publish a well-formed, finite, correctly hashed sample that is
// still impossible. Every received state and reference is checked against the scenario
// every process holds, before it is stored:
//   step        no more than `step_window` steps ahead of the receiver's own step (a far-
//               future step would otherwise stay the newest sample for the whole flight);
//   position    inside the mission's box: the path's and the vehicles' start positions,
//               grown by the largest slot offset and `margin_m`, from `floor_m` up to the
//               highest altitude the scenario flies plus margin_m;
//   velocity    no faster than `max_speed_mps` (3x the flight envelope's, at least 20 m/s);
//   horizon     a reference's consecutive positions consistent with its own velocities to
//               within max_speed_mps * dt per step.
// A pure check: the same answer in every process, and nothing a real flight sends fails it
// (tests/test_plausibility.cpp flies every shipped scenario through it).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "skein/link/messages.hpp"
#include "skein/mission/scenario.hpp"

namespace skein {

struct Plausibility {
  Eigen::AlignedBox3d box;
  double max_speed_mps = 20.0;
  std::int64_t step_window = 0;
  double dt_s = 0.02;

  static constexpr double kMarginM = 100.0;
  static constexpr double kFloorM = -5.0;

  static Plausibility of(const Scenario& sc);
  /// "" when plausible, else the reason (a short fixed phrase, for counting).
  const char* check(const VehicleStateMsg& m, std::int64_t now_step) const;
  const char* check(const FormationRefMsg& m, std::int64_t now_step) const;
};

}  // namespace skein
