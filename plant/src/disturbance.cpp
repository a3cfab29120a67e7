#include "skein/plant/disturbance.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace skein::plant {

std::uint64_t Rng::next_u64() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double Rng::uniform() {
  // 53 random bits mapped to (0, 1).
  return (static_cast<double>(next_u64() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  const double th = 2.0 * M_PI * uniform();
  spare_ = r * std::sin(th);
  has_spare_ = true;
  return r * std::cos(th);
}

void DisturbanceParams::validate() const {
  auto nonneg = [](double v, const char* name) {
    if (!std::isfinite(v) || v < 0)
      throw std::invalid_argument(std::string("disturbance.") + name + ": must be finite and >= 0");
  };
  if (!wind_mean_W_mps.allFinite())
    throw std::invalid_argument("disturbance.wind_mps: must be finite");
  nonneg(gust_sigma_mps, "gust_sigma_mps");
  nonneg(noise_position_m, "noise_position_m");
  nonneg(noise_velocity_mps, "noise_velocity_mps");
  nonneg(noise_attitude_rad, "noise_attitude_rad");
  nonneg(noise_rate_radps, "noise_rate_radps");
  if (!std::isfinite(gust_time_constant_s) || gust_time_constant_s <= 0)
    throw std::invalid_argument("disturbance.gust_time_constant_s: must be finite and > 0");
}

Eigen::Vector3d Disturbance::advance_wind(double dt_s) {
  if (p_.gust_sigma_mps > 0) {
    const double a = std::exp(-dt_s / p_.gust_time_constant_s);
    const double s = std::sqrt(1.0 - a * a) * p_.gust_sigma_mps;
    for (int i = 0; i < 3; ++i) gust_W_(i) = a * gust_W_(i) + s * rng_.normal();
  }
  return p_.wind_mean_W_mps + gust_W_;
}

QuadrotorState Disturbance::measure(const QuadrotorState& truth) {
  if (!p_.any_noise()) return truth;
  QuadrotorState m = truth;
  auto noise3 = [&](double sigma) {
    return Eigen::Vector3d(sigma * rng_.normal(), sigma * rng_.normal(), sigma * rng_.normal());
  };
  m.p_W += noise3(p_.noise_position_m);
  m.v_W += noise3(p_.noise_velocity_mps);
  const Eigen::Vector3d dth = noise3(p_.noise_attitude_rad);
  m.q_WB = (truth.q_WB * Eigen::Quaterniond(1.0, 0.5 * dth.x(), 0.5 * dth.y(), 0.5 * dth.z()))
               .normalized();
  m.w_B += noise3(p_.noise_rate_radps);
  return m;
}

}  // namespace skein::plant
