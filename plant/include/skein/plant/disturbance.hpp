// Seeded, reproducible disturbances: wind with gusts, and sensor noise.
//
//   wind_W(t) = wind_mean_W + g(t),  g(k+1) = a g(k) + sqrt(1 - a^2) sigma n(k),
//   a = exp(-dt / tau_gust), n ~ N(0, I)      (first-order Gauss-Markov gusts, per axis)
//
// The random stream is a SplitMix64 generator with Box-Muller normals, written out here so
// that the same seed gives the same numbers on every platform and standard library.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "skein/plant/quadrotor.hpp"

namespace skein::plant {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next_u64();
  double uniform();  // (0, 1)
  double normal();   // N(0, 1)

 private:
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

struct DisturbanceParams {
  Eigen::Vector3d wind_mean_W_mps = Eigen::Vector3d::Zero();
  double gust_sigma_mps = 0.0;        // 0: no gusts
  double gust_time_constant_s = 2.0;
  double noise_position_m = 0.0;      // sensor noise standard deviations; 0: none
  double noise_velocity_mps = 0.0;
  double noise_attitude_rad = 0.0;
  double noise_rate_radps = 0.0;
  std::uint64_t seed = 1;

  void validate() const;  // throws std::invalid_argument
  bool any_noise() const {
    return noise_position_m > 0 || noise_velocity_mps > 0 || noise_attitude_rad > 0 ||
           noise_rate_radps > 0;
  }
};

class Disturbance {
 public:
  explicit Disturbance(const DisturbanceParams& p) : p_(p), rng_(p.seed) {}
  /// Advances the gust process by dt_s and returns the wind for the next interval.
  Eigen::Vector3d advance_wind(double dt_s);
  /// What the vehicle's sensors report of the true state.
  QuadrotorState measure(const QuadrotorState& truth);

 private:
  DisturbanceParams p_;
  Rng rng_;
  Eigen::Vector3d gust_W_ = Eigen::Vector3d::Zero();
};

}  // namespace skein::plant
