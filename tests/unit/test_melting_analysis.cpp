// The onset and the steady window of a molten-mass curve, on curves whose answers are known.
#include <meltsim/solver/melting_analysis.hpp>

#include <gtest/gtest.h>

#include <cmath>

using meltsim::solver::analyse_melting;
using History = std::vector<std::pair<double, double>>;

namespace {
constexpr double kMass = 0.012;  // kg

// m(t) sampled every dt from 0 to t_end
template <class F>
History sample(F m, double t_end, double dt) {
  History h;
  for (int i = 0; i * dt <= t_end + 1e-12; ++i) h.emplace_back(i * dt, m(i * dt));
  return h;
}
}  // namespace

TEST(MeltingAnalysis, LinearAfterAnOnsetGivesItsSlopeOverTheWholeStretch) {
  const double rate = 2e-3 / 60;  // 2 g/min in kg/s
  const double t0 = 6.3;          // melting starts
  const auto h = sample([&](double t) { return t > t0 ? rate * (t - t0) : 0.0; }, 60, 0.5);
  const auto a = analyse_melting(h, kMass);
  ASSERT_TRUE(a.onset_s.has_value());
  EXPECT_NEAR(*a.onset_s, t0 + 1e-3 * kMass / rate, 1e-9);  // where 0.1 % of the mass has melted
  EXPECT_NEAR(a.rate_g_per_min, 2.0, 1e-9);
  EXPECT_TRUE(a.steady);
  EXPECT_LE(a.window_s[0], t0 + 1.0);  // from the first row past the onset
  EXPECT_DOUBLE_EQ(a.window_s[1], 60);
}

TEST(MeltingAnalysis, ACurveStillSpeedingUpIsSteadyOnlyOverItsLastThird) {
  // m = c t^2: the halves of [a, T] differ by (T - a) / (T + a) of the slope: 20 % from a = 2/3 T
  const double c = 1e-6;
  const auto h = sample([&](double t) { return c * t * t; }, 30, 0.1);
  const auto a = analyse_melting(h, kMass);
  EXPECT_TRUE(a.steady);
  EXPECT_NEAR(a.window_s[0], 20.0, 0.3);
  EXPECT_NEAR(a.rate_g_per_min, c * (20 + 30) * 1e3 * 60, 0.02 * c * 50 * 1e3 * 60);
}

TEST(MeltingAnalysis, ARateThatChangesHalfwayTakesTheLaterRate) {
  // 1 g/min until 30 s, then 3 g/min: the steady window is the later stretch (it may reach a little
  // up to a sixth of its length into the first, while the halves still agree within 20 %), the
  // rate within 10 % of 3 g/min
  const double r1 = 1e-3 / 60, r2 = 3e-3 / 60;
  const auto h = sample([&](double t) { return t < 30 ? r1 * t : r1 * 30 + r2 * (t - 30); }, 60, 0.5);
  const auto a = analyse_melting(h, kMass);
  EXPECT_TRUE(a.steady);
  EXPECT_GE(a.window_s[0], 22.0) << a.rate_g_per_min;
  EXPECT_NEAR(a.rate_g_per_min, 3.0, 0.3);
}

TEST(MeltingAnalysis, NothingMeltedHasNoOnsetAndNoRate) {
  const auto h = sample([](double) { return 0.0; }, 10, 0.5);
  const auto a = analyse_melting(h, kMass);
  EXPECT_FALSE(a.onset_s.has_value());
  EXPECT_FALSE(a.steady);
  EXPECT_DOUBLE_EQ(a.rate_g_per_min, 0.0);
}

TEST(MeltingAnalysis, TooFewRowsAfterTheOnsetAreNotSteady) {
  const auto h = sample([](double t) { return t > 9.0 ? 1e-4 * (t - 9.0) : 0.0; }, 10, 0.5);
  const auto a = analyse_melting(h, kMass);
  ASSERT_TRUE(a.onset_s.has_value());
  EXPECT_FALSE(a.steady);
  EXPECT_GT(a.rate_g_per_min, 0.0);
}

TEST(MeltingAnalysis, RateOverAWindowIsTheSlopeOfThatWindowOnly) {
  // Lost mass: 1 g/min until 20 s, then 4 g/min; the window [30, 60] sees only the second slope.
  const auto h = sample([](double t) { return (t < 20 ? t : 20 + 4 * (t - 20)) * 1e-3 / 60; }, 60, 0.5);
  EXPECT_NEAR(meltsim::solver::rate_over(h, 30, 60), 4.0, 1e-9);
  EXPECT_NEAR(meltsim::solver::rate_over(h, 0, 19.5), 1.0, 1e-9);
  EXPECT_EQ(meltsim::solver::rate_over(h, 70, 80), 0.0);  // no rows: no rate
}
