#include "skein/plant/sensors.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace skein::plant {

void SensorParams::validate(double control_dt_s) const {
  if (!enabled) return;
  auto check = [](double v, bool ok, const char* key, const char* what) {
    if (!std::isfinite(v) || !ok) throw std::invalid_argument(std::string("sensors.") + key + ": " + what);
  };
  // Where the filter's equations hold: a GNSS fix with some noise, no faster than the
  // control loop; a scenario's plausible ranges are its key table's (mission/keys.hpp).
  check(gnss_rate_hz, gnss_rate_hz > 0 && gnss_rate_hz * control_dt_s <= 1.0 + 1e-9, "gnss.rate_hz",
        "must be > 0 and at most 1 / timing.control_dt_s");
  check(gnss_sigma_horizontal_m, gnss_sigma_horizontal_m > 0, "gnss.sigma_horizontal_m", "must be > 0");
  check(gnss_sigma_vertical_m, gnss_sigma_vertical_m > 0, "gnss.sigma_vertical_m", "must be > 0");
  check(gnss_sigma_velocity_mps, gnss_sigma_velocity_mps > 0, "gnss.sigma_velocity_mps", "must be > 0");
  check(attitude_sigma_rad, attitude_sigma_rad >= 0, "attitude.sigma_deg", "must be >= 0");
  check(attitude_bias_sigma_rad, attitude_bias_sigma_rad >= 0, "attitude.bias_sigma_deg", "must be >= 0");
  check(gyro_sigma_radps, gyro_sigma_radps >= 0, "gyro.sigma_degps", "must be >= 0");
  check(gyro_bias_sigma_radps, gyro_bias_sigma_radps >= 0, "gyro.bias_sigma_degps", "must be >= 0");
}

int SensorParams::gnss_every_steps(double control_dt_s) const {
  return std::max(1, static_cast<int>(std::lround(1.0 / (gnss_rate_hz * control_dt_s))));
}

Sensors::Sensors(const SensorParams& p, double control_dt_s, std::uint64_t seed)
    : p_(p), every_(p.gnss_every_steps(control_dt_s)), rng_(seed) {
  b_att_ = normal3(p.attitude_bias_sigma_rad, p.attitude_bias_sigma_rad, p.attitude_bias_sigma_rad);
  b_gyro_ = normal3(p.gyro_bias_sigma_radps, p.gyro_bias_sigma_radps, p.gyro_bias_sigma_radps);
}

Eigen::Vector3d Sensors::normal3(double sx, double sy, double sz) {
  const double a = rng_.normal(), b = rng_.normal(), c = rng_.normal();
  return Eigen::Vector3d(sx * a, sy * b, sz * c);
}

Measurement Sensors::measure(std::int64_t k, const QuadrotorState& truth) {
  Measurement m;
  m.fix = k % every_ == 0;
  if (m.fix) {
    m.p_W = truth.p_W + normal3(p_.gnss_sigma_horizontal_m, p_.gnss_sigma_horizontal_m, p_.gnss_sigma_vertical_m);
    const double s = p_.gnss_sigma_velocity_mps;
    m.v_W = truth.v_W + normal3(s, s, s);
  }
  const double sa = p_.attitude_sigma_rad, sw = p_.gyro_sigma_radps;
  const Eigen::Vector3d dth = b_att_ + normal3(sa, sa, sa);
  m.q_WB = (truth.q_WB * Eigen::Quaterniond(1.0, 0.5 * dth.x(), 0.5 * dth.y(), 0.5 * dth.z())).normalized();
  m.w_B = truth.w_B + b_gyro_ + normal3(sw, sw, sw);
  return m;
}

}  // namespace skein::plant
