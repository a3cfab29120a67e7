// The atmosphere against its specification: Dryden components against their closed-form
// variance and autocorrelation (long seeded runs, tolerances from the sample size), the
// low-altitude scales against MIL-F-8785C, the frozen field's delay along the wind, the
// mean-wind profiles, and the Gauss-Markov gusts.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "skein/plant/atmosphere.hpp"

using namespace skein::plant;

namespace {

struct Stats {
  double var = 0.0;
  std::vector<double> rho;  // normalized autocorrelation at the requested lags
};

Stats sample_stats(DrydenFilter f, Rng rng, std::size_t n, const std::vector<int>& lags) {
  std::vector<double> y(n);
  f.start(&rng);
  for (std::size_t i = 0; i < n; ++i) y[i] = f.step(&rng);
  Stats s;
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(n);
  for (double v : y) s.var += (v - mean) * (v - mean);
  s.var /= static_cast<double>(n);
  for (int L : lags) {
    double c = 0.0;
    for (std::size_t i = 0; i + static_cast<std::size_t>(L) < n; ++i) c += (y[i] - mean) * (y[i + L] - mean);
    s.rho.push_back(c / static_cast<double>(n - L) / s.var);
  }
  return s;
}

}  // namespace

TEST(Dryden, LowAltitudeScalesFollowTheSpecification) {
  // h = 100 ft: sigma_w = 0.1 W20, sigma_u = sigma_w / (0.177 + 0.0823)^0.4, L_u = h / (...)^1.2.
  const DrydenScales s = dryden_low_altitude(100 * 0.3048, 10.0);
  const double d = 0.177 + 0.000823 * 100;
  EXPECT_NEAR(s.sigma_mps(2), 1.0, 1e-12);
  EXPECT_NEAR(s.sigma_mps(0), 1.0 / std::pow(d, 0.4), 1e-12);
  EXPECT_NEAR(s.sigma_mps(1), s.sigma_mps(0), 0.0);
  EXPECT_NEAR(s.length_m(2), 30.48, 1e-9);
  EXPECT_NEAR(s.length_m(0), 100.0 / std::pow(d, 1.2) * 0.3048, 1e-9);
  // Below 10 ft the scales are those of 10 ft.
  const DrydenScales low = dryden_low_altitude(1.0, 10.0), ten = dryden_low_altitude(3.048, 10.0);
  EXPECT_EQ(low.length_m, ten.length_m);
  EXPECT_EQ(low.sigma_mps, ten.sigma_mps);
  EXPECT_NEAR(TurbulenceParams::preset_w20_mps("moderate"), 30 * 0.514444, 1e-9);
  EXPECT_THROW(TurbulenceParams::preset_w20_mps("gale"), std::invalid_argument);
}

TEST(Dryden, LongitudinalComponentHasItsVarianceAndExponentialCorrelation) {
  const double sigma = 1.3, L = 20.0, V = 5.0, dt = 0.05;  // T = L / V = 4 s
  const std::size_t n = 2000000;                           // 100 000 s: 25 000 correlation times
  const std::vector<int> lags{20, 80, 160};                // 1, 4, 8 s
  const Stats s = sample_stats(DrydenFilter(false, sigma, L, V, dt), Rng(11), n, lags);
  // Standard error of a sample variance of an exponentially correlated process:
  // sigma^2 sqrt(2 T / (n dt)) (about 0.9 % here); 5 standard errors.
  const double se = std::sqrt(2.0 * (L / V) / (n * dt));
  EXPECT_NEAR(s.var, sigma * sigma, 5 * se * sigma * sigma);
  for (size_t i = 0; i < lags.size(); ++i)
    EXPECT_NEAR(s.rho[i], std::exp(-V * lags[i] * dt / L), 5 * se) << "lag " << lags[i];
}

TEST(Dryden, LateralAndVerticalComponentsHaveTheirVarianceAndCorrelation) {
  const double sigma = 0.8, L = 10.0, V = 4.0, dt = 0.02;  // T = 2.5 s
  const std::size_t n = 4000000;                           // 80 000 s
  const std::vector<int> lags{25, 125, 250, 500};          // x = 0.2, 1, 2, 4
  const Stats s = sample_stats(DrydenFilter(true, sigma, L, V, dt), Rng(12), n, lags);
  const double se = std::sqrt(2.0 * (L / V) / (n * dt));
  EXPECT_NEAR(s.var, sigma * sigma, 5 * se * sigma * sigma);
  for (size_t i = 0; i < lags.size(); ++i) {
    const double x = V * lags[i] * dt / L;
    EXPECT_NEAR(s.rho[i], (1.0 - x / 2.0) * std::exp(-x), 5 * se) << "x = " << x;
  }
}

TEST(TurbulenceField, IsFrozenAndCarriedDownwindAtTheAdvectionSpeed) {
  AtmosphereParams p;
  p.wind_W_mps = Eigen::Vector3d(3.0, 4.0, 0.0);  // 5 m/s towards (0.6, 0.8)
  p.turbulence.enabled = true;
  p.turbulence.w20_mps = TurbulenceParams::preset_w20_mps("light");
  p.turbulence.height_m = 10.0;
  const TurbulenceField f(p, 100.0, 200.0, 0.05);
  EXPECT_DOUBLE_EQ(f.advection_speed_mps(), 5.0);
  const Eigen::Vector3d a(0, 0, 10), b = a + 10.0 * Eigen::Vector3d(0.6, 0.8, 0.0);  // 10 m downwind
  const Eigen::Vector3d side = a + 10.0 * Eigen::Vector3d(-0.8, 0.6, 0.0);          // 10 m across
  double moved = 0.0;
  for (double t = 10.0; t < 90.0; t += 0.05) {
    ASSERT_LT((f.at(t + 2.0, b) - f.at(t, a)).norm(), 1e-9) << "the gust reaches b 10 m / 5 m/s later";
    ASSERT_LT((f.at(t, side) - f.at(t, a)).norm(), 1e-9) << "no decorrelation across the wind";
    moved = std::max(moved, (f.at(t, a) - f.at(10.0, a)).norm());
  }
  EXPECT_GT(moved, 0.5) << "the field varies in time";
  AtmosphereParams q = p;
  EXPECT_EQ(TurbulenceField(q, 100.0, 200.0, 0.05).at(33.3, a), f.at(33.3, a)) << "seeded";
  q.seed = 2;
  EXPECT_NE(TurbulenceField(q, 100.0, 200.0, 0.05).at(33.3, a), f.at(33.3, a));
}

TEST(WindProfile, MatchesTheReferenceHeightAndTheLawAbove) {
  AtmosphereParams p;
  p.wind_W_mps = Eigen::Vector3d(5.0, 0.0, 0.5);
  p.profile = WindProfile::Logarithmic;
  EXPECT_NEAR(p.mean_wind_W(6.0).x(), 5.0, 1e-12);
  EXPECT_NEAR(p.mean_wind_W(12.0).x(), 5.0 * std::log(12.0 / 0.03) / std::log(6.0 / 0.03), 1e-12);
  EXPECT_EQ(p.mean_wind_W(0.01).x(), 0.0);
  EXPECT_EQ(p.mean_wind_W(12.0).z(), 0.5) << "the updraft is uniform";
  p.profile = WindProfile::PowerLaw;
  EXPECT_NEAR(p.mean_wind_W(24.0).x(), 5.0 * std::pow(4.0, 1.0 / 7.0), 1e-12);
  p.profile = WindProfile::Uniform;
  EXPECT_EQ(p.mean_wind_W(100.0), p.wind_W_mps);
}

TEST(Gusts, SameSeedSameStreamHaveTheirVarianceAndMayBeHorizontalOnly) {
  AtmosphereParams p;
  p.gusts.sigma_mps = 1.5;
  p.gusts.sigma_vertical_mps = 0.0;
  p.seed = 42;
  Atmosphere a(p, 3, nullptr), b(p, 3, nullptr);
  double sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d wa = a.wind(i * 0.01, Eigen::Vector3d::Zero(), 0.01);
    ASSERT_EQ(wa, b.wind(i * 0.01, Eigen::Vector3d::Zero(), 0.01));
    ASSERT_EQ(wa.z(), 0.0);
    sum2 += wa.x() * wa.x();
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 1.5, 0.15);
}
