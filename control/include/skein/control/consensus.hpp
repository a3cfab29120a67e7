// Distributed consensus on the formation error (control.md): follower i shifts the
// horizontal part of its MPC reference by
//   c_i = gamma * sum_j a_ij sat(e_j - e_i),   sat(d) = d min(1, d_max / |d|)      (1)
// where e_j is follower j's own published formation error (p_j - p_j,des), a_ij = 1 for
// the neighbours of i (every follower when all_to_all), and only neighbours in
// Mode::Tracking count (with `nearest`, only the k closest of those). The saturation
// bounds what one faulty neighbour can do to i (gamma d_max per neighbour); see
// docs/control.md.
#pragma once

#include <limits>
#include <map>
#include <vector>

#include <Eigen/Core>

#include "skein/link/messages.hpp"

namespace skein {

struct ConsensusParams {
  double gain = 0.3;   // gamma
  double max_difference_m = 0.5;  // each |e_j - e_i| is clipped to this (saturated consensus)
  bool all_to_all = true;
  std::map<int, std::vector<int>> neighbours;  // used when !all_to_all
  // Capped: of the graph's neighbours in the inbox, only the `nearest` closest (horizontal
  // distance of their samples, the lower id on a tie), summed in id order; 0: all of them.
  int nearest = 0;
  static constexpr int kMaxNearest = 32;
  // Every follower of an all-to-all graph within this horizontal distance (set from
  // controller.listen_radius_m: the followers a vehicle listens to); infinite: all.
  double radius_m = std::numeric_limits<double>::infinity();
  void validate() const;
};

/// Equation (1) from the neighbours' latest published formation errors in the inbox;
/// p_self: where the vehicle is (the nearest cap measures from it).
Eigen::Vector2d consensus_correction(int self_id, const Eigen::Vector2d& e_self, const Eigen::Vector3d& p_self,
                                     const Inbox& inbox, const ConsensusParams& params);

}  // namespace skein
