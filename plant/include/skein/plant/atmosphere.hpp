// The air a vehicle flies in: a mean wind with an optional profile in height, Dryden
// turbulence (MIL-F-8785C / MIL-HDBK-1797, low-altitude form), and the older first-order
// Gauss-Markov gusts. Seeded and deterministic. Equations and discretization:
// docs/atmosphere.md.
//
// Mean wind (horizontal part; the vertical part, an updraft, is uniform):
//   uniform:      W(h) = W_ref
//   logarithmic:  W(h) = W_ref ln(h / z0) / ln(h_ref / z0)    (0 below z0)
//   power_law:    W(h) = W_ref (h / h_ref)^alpha
//   W_ref is the wind at h_ref (6 m = 20 ft by default, the height of the Dryden W20).
//
// Dryden, low altitude, h in feet clamped to [10, 1000] (converted to metres after):
//   sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
//   L_w = h,            L_u = L_v = h / (0.177 + 0.000823 h)^1.2
//   H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
//   H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2
//   H_w(s) likewise with sigma_w, L_w
//   autocorrelations: R_u(tau) = sigma_u^2 e^-x,  R_v(tau) = sigma_v^2 (1 - x/2) e^-x,
//   x = V |tau| / L. W20 is a preset's (light 15 kt, moderate 30 kt, severe 45 kt) or given.
// Frozen field (Taylor): one realization per flight, shared by all vehicles, advected with
// the mean wind at speed V: a vehicle at p sees the field at t - (p . w^) / V, so vehicles
// in line with the wind meet the same gust one after the other. u is along the mean wind
// direction w^ (x when there is no wind), v to its left, w up.
// Gusts (per vehicle, independent): g(k+1) = a g(k) + sqrt(1 - a^2) sigma n(k), a = e^-dt/tau.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "skein/plant/random.hpp"

namespace skein::plant {

enum class WindProfile { Uniform, Logarithmic, PowerLaw };

struct TurbulenceParams {
  bool enabled = false;
  double w20_mps = 0.0;           // wind speed at 20 ft that sets the intensities
  double height_m = 10.0;         // height at which intensities and scales are taken
  double advection_speed_mps = 0.0;  // V; 0: max(|mean wind at height_m|, 1 m/s)
  /// A named preset's W20 (light, moderate, severe); throws std::invalid_argument.
  static double preset_w20_mps(const std::string& name);
};

struct GustParams {
  double sigma_mps = 0.0;           // horizontal, per axis; 0: none
  double sigma_vertical_mps = 0.0;  // vertical
  double time_constant_s = 2.0;
};

struct AtmosphereParams {
  Eigen::Vector3d wind_W_mps = Eigen::Vector3d::Zero();  // at reference_height_m; z: updraft
  double reference_height_m = 6.0;
  WindProfile profile = WindProfile::Uniform;
  double roughness_length_m = 0.03;  // logarithmic
  double power_exponent = 1.0 / 7.0; // power_law
  TurbulenceParams turbulence;
  GustParams gusts;
  std::uint64_t seed = 1;

  void validate() const;  // throws std::invalid_argument naming the key
  /// The mean wind at height h (m above the ground, z = 0).
  Eigen::Vector3d mean_wind_W(double h_m) const;
};

/// Intensities (m/s) and length scales (m) of the three Dryden components.
struct DrydenScales {
  Eigen::Vector3d sigma_mps = Eigen::Vector3d::Zero();  // u, v, w
  Eigen::Vector3d length_m = Eigen::Vector3d::Zero();
};
DrydenScales dryden_low_altitude(double height_m, double w20_mps);

/// One Dryden component as an exact discrete-time shaping filter at step dt: the first-order
/// form (u) or the second-order form with its zero (v, w). x(k+1) = F x(k) + G n(k),
/// y = H x, n ~ N(0, I); stationary from the first sample.
class DrydenFilter {
 public:
  DrydenFilter(bool second_order, double sigma_mps, double length_m, double speed_mps, double dt_s);
  /// A draw from the stationary distribution.
  void start(Rng* rng);
  double step(Rng* rng);
  double value() const { return H_.dot(x_); }

 private:
  Eigen::Matrix2d F_ = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d G_ = Eigen::Matrix2d::Zero();   // chol of the discrete noise covariance
  Eigen::Matrix2d P0_ = Eigen::Matrix2d::Zero();  // chol of the stationary covariance
  Eigen::RowVector2d H_ = Eigen::RowVector2d::Zero();
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
};

/// The frozen turbulence field of one flight of duration_s, for vehicles within extent_m
/// of the origin: sampled every dt_s over [-extent / V, duration + extent / V], interpolated
/// linearly, held beyond.
class TurbulenceField {
 public:
  TurbulenceField(const AtmosphereParams& p, double duration_s, double extent_m, double dt_s);
  /// The turbulent velocity (world frame) seen at time t by a vehicle at p.
  Eigen::Vector3d at(double t_s, const Eigen::Vector3d& p_W) const;
  double advection_speed_mps() const { return speed_; }
  const DrydenScales& scales() const { return scales_; }

 private:
  DrydenScales scales_;
  double speed_ = 1.0, t0_ = 0.0, dt_ = 0.1;
  Eigen::Vector2d dir_ = Eigen::Vector2d::UnitX();  // mean wind direction (horizontal)
  std::vector<Eigen::Vector3d> samples_;            // u, v, w
};

/// One vehicle's air: the shared field plus its own gust stream.
class Atmosphere {
 public:
  Atmosphere(const AtmosphereParams& p, int vehicle_id, std::shared_ptr<const TurbulenceField> field);
  /// Advances the gusts by dt_s and returns the air velocity at (t, p) for the next interval.
  Eigen::Vector3d wind(double t_s, const Eigen::Vector3d& p_W, double dt_s);

 private:
  AtmosphereParams p_;
  Rng rng_;
  std::shared_ptr<const TurbulenceField> field_;
  Eigen::Vector3d gust_W_ = Eigen::Vector3d::Zero();
};

}  // namespace skein::plant
