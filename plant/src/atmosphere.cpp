#include "skein/plant/atmosphere.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

namespace skein::plant {
namespace {

constexpr double kFt = 0.3048;   // m per foot
constexpr double kKnot = 0.514444;  // m/s per knot

void require(bool ok, const std::string& msg) {
  if (!ok) throw std::invalid_argument(msg);
}

/// A square root S of a symmetric positive semi-definite M: S S^T = M.
Eigen::Matrix2d psd_sqrt(const Eigen::Matrix2d& M) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (M + M.transpose()));
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

}  // namespace

double TurbulenceParams::preset_w20_mps(const std::string& name) {
  if (name == "light") return 15.0 * kKnot;
  if (name == "moderate") return 30.0 * kKnot;
  if (name == "severe") return 45.0 * kKnot;
  throw std::invalid_argument("atmosphere.turbulence: unknown preset '" + name +
                              "' (light, moderate, severe, or a mapping)");
}

void AtmosphereParams::validate() const {
  require(wind_W_mps.allFinite() && wind_W_mps.norm() <= 50.0, "atmosphere.wind_mps: must be finite, |w| <= 50 m/s");
  require(std::isfinite(reference_height_m) && reference_height_m > 0 && reference_height_m <= 1000,
          "atmosphere.reference_height_m: must be in (0, 1000]");
  require(std::isfinite(roughness_length_m) && roughness_length_m > 0 && roughness_length_m < reference_height_m,
          "atmosphere.roughness_length_m: must be in (0, reference_height_m)");
  require(std::isfinite(power_exponent) && power_exponent >= 0 && power_exponent <= 1,
          "atmosphere.power_exponent: must be in [0, 1]");
  const TurbulenceParams& t = turbulence;
  require(std::isfinite(t.w20_mps) && t.w20_mps >= 0 && t.w20_mps <= 50,
          "atmosphere.turbulence.wind_at_6m_mps: must be in [0, 50]");
  require(std::isfinite(t.height_m) && t.height_m > 0 && t.height_m <= 1000,
          "atmosphere.turbulence.height_m: must be in (0, 1000]");
  require(std::isfinite(t.advection_speed_mps) && t.advection_speed_mps >= 0 && t.advection_speed_mps <= 100,
          "atmosphere.turbulence.advection_speed_mps: must be in [0, 100] (0: from the mean wind)");
  require(std::isfinite(gusts.sigma_mps) && gusts.sigma_mps >= 0 && gusts.sigma_mps <= 20,
          "atmosphere.gusts.sigma_mps: must be in [0, 20]");
  require(std::isfinite(gusts.sigma_vertical_mps) && gusts.sigma_vertical_mps >= 0 && gusts.sigma_vertical_mps <= 20,
          "atmosphere.gusts.sigma_vertical_mps: must be in [0, 20]");
  require(std::isfinite(gusts.time_constant_s) && gusts.time_constant_s > 0 && gusts.time_constant_s <= 1e4,
          "atmosphere.gusts.time_constant_s: must be in (0, 1e4]");
}

Eigen::Vector3d AtmosphereParams::mean_wind_W(double h_m) const {
  double f = 1.0;
  const double h = std::max(h_m, 0.0);
  switch (profile) {
    case WindProfile::Uniform: break;
    case WindProfile::Logarithmic:
      f = h <= roughness_length_m ? 0.0 : std::log(h / roughness_length_m) / std::log(reference_height_m / roughness_length_m);
      break;
    case WindProfile::PowerLaw: f = std::pow(h / reference_height_m, power_exponent); break;
  }
  return Eigen::Vector3d(f * wind_W_mps.x(), f * wind_W_mps.y(), wind_W_mps.z());
}

DrydenScales dryden_low_altitude(double height_m, double w20_mps) {
  const double h = std::clamp(height_m / kFt, 10.0, 1000.0);  // ft
  const double d = 0.177 + 0.000823 * h;
  DrydenScales s;
  const double sw = 0.1 * w20_mps, su = sw / std::pow(d, 0.4);
  s.sigma_mps = Eigen::Vector3d(su, su, sw);
  const double lu = h / std::pow(d, 1.2) * kFt;
  s.length_m = Eigen::Vector3d(lu, lu, h * kFt);
  return s;
}

DrydenFilter::DrydenFilter(bool second_order, double sigma, double length_m, double speed_mps, double dt) {
  const double T = length_m / speed_mps;  // s
  if (!second_order) {
    const double a = std::exp(-dt / T);
    F_(0, 0) = a;
    G_(0, 0) = sigma * std::sqrt(1.0 - a * a);
    P0_(0, 0) = sigma;
    H_(0) = 1.0;
    return;
  }
  // (1 + sqrt3 T s) / (1 + T s)^2 in controllable form; stationary covariance of the
  // states P = diag(T^3 / 4, T / 4), output variance 1 / T before the gain sigma sqrt(T).
  Eigen::Matrix2d A;
  A << 0.0, 1.0, -1.0 / (T * T), -2.0 / T;
  const Eigen::Vector2d B(0.0, 1.0);
  H_ << sigma * std::sqrt(T) / (T * T), sigma * std::sqrt(T) * std::sqrt(3.0) / T;
  // Van Loan: exp([[-A, B B^T], [0, A^T]] dt) = [[., F^-1 Q], [0, F^T]].
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  M.topLeftCorner<2, 2>() = -A * dt;
  M.topRightCorner<2, 2>() = B * B.transpose() * dt;
  M.bottomRightCorner<2, 2>() = A.transpose() * dt;
  const Eigen::Matrix4d E = M.exp();
  F_ = E.bottomRightCorner<2, 2>().transpose();
  G_ = psd_sqrt(F_ * E.topRightCorner<2, 2>());
  P0_ = psd_sqrt(Eigen::Vector2d(T * T * T / 4.0, T / 4.0).asDiagonal().toDenseMatrix());
}

void DrydenFilter::start(Rng* rng) {
  const Eigen::Vector2d n(rng->normal(), rng->normal());
  x_ = P0_ * n;
}

double DrydenFilter::step(Rng* rng) {
  const Eigen::Vector2d n(rng->normal(), rng->normal());
  x_ = F_ * x_ + G_ * n;
  return value();
}

TurbulenceField::TurbulenceField(const AtmosphereParams& p, double duration_s, double extent_m, double dt_s) {
  const TurbulenceParams& tp = p.turbulence;
  scales_ = dryden_low_altitude(tp.height_m, tp.w20_mps);
  const Eigen::Vector2d w = p.mean_wind_W(tp.height_m).head<2>();
  speed_ = tp.advection_speed_mps > 0 ? tp.advection_speed_mps : std::max(w.norm(), 1.0);
  if (w.norm() > 1e-9) dir_ = w.normalized();
  t0_ = -extent_m / speed_;
  dt_ = dt_s;
  const std::size_t n = static_cast<std::size_t>(std::ceil((duration_s - 2.0 * t0_) / dt_s)) + 2;
  samples_.resize(n);
  Rng rng(stream_seed(p.seed, -1, 7));
  DrydenFilter f[3] = {DrydenFilter(false, scales_.sigma_mps(0), scales_.length_m(0), speed_, dt_s),
                       DrydenFilter(true, scales_.sigma_mps(1), scales_.length_m(1), speed_, dt_s),
                       DrydenFilter(true, scales_.sigma_mps(2), scales_.length_m(2), speed_, dt_s)};
  for (DrydenFilter& c : f) c.start(&rng);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) samples_[i](c) = i == 0 ? f[c].value() : f[c].step(&rng);
}

Eigen::Vector3d TurbulenceField::at(double t_s, const Eigen::Vector3d& p_W) const {
  const double te = t_s - dir_.dot(p_W.head<2>()) / speed_;  // frozen field, advected along dir
  const double x = std::clamp((te - t0_) / dt_, 0.0, static_cast<double>(samples_.size() - 1));
  const std::size_t i = std::min(static_cast<std::size_t>(x), samples_.size() - 2);
  const double f = x - static_cast<double>(i);
  const Eigen::Vector3d uvw = (1.0 - f) * samples_[i] + f * samples_[i + 1];
  return Eigen::Vector3d(uvw(0) * dir_.x() - uvw(1) * dir_.y(), uvw(0) * dir_.y() + uvw(1) * dir_.x(), uvw(2));
}

Atmosphere::Atmosphere(const AtmosphereParams& p, int vehicle_id, std::shared_ptr<const TurbulenceField> field)
    : p_(p), rng_(stream_seed(p.seed, vehicle_id, 0)), field_(std::move(field)) {}

Eigen::Vector3d Atmosphere::wind(double t_s, const Eigen::Vector3d& p_W, double dt_s) {
  const GustParams& g = p_.gusts;
  if (g.sigma_mps > 0 || g.sigma_vertical_mps > 0) {
    const double a = std::exp(-dt_s / g.time_constant_s), s = std::sqrt(1.0 - a * a);
    for (int i = 0; i < 3; ++i) gust_W_(i) = a * gust_W_(i) + s * (i < 2 ? g.sigma_mps : g.sigma_vertical_mps) * rng_.normal();
  }
  Eigen::Vector3d w = p_.mean_wind_W(p_W.z()) + gust_W_;
  if (field_) w += field_->at(t_s, p_W);
  return w;
}

}  // namespace skein::plant
