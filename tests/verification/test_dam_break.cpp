// The dam break of Martin & Moyce (1952) (shared/reference/benchmarks.md, "Flow") on the flow solver
// at the 2.5 mm cells of OpenFOAM's damBreak tutorial: the surge front Z = x / a against the
// measured one. The experiment's gate needs time to open, so only tau >= 1.4 is compared; the
// bound (12 %) is what this VOF resolves at 2.5 mm (measured: within 8 %). Slow (~15 s).
#include <meltsim/solver/fluid/dam_break.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

using namespace meltsim::solver::fluid;

TEST(DamBreak, FrontFollowsMartinMoyce) {
  // (tau, Z) from benchmarks.md
  const std::array<std::pair<double, double>, 14> measured{{{0, 1.00},
                                                            {0.41, 1.11},
                                                            {0.84, 1.23},
                                                            {1.19, 1.44},
                                                            {1.43, 1.67},
                                                            {1.63, 1.89},
                                                            {1.82, 2.11},
                                                            {1.97, 2.33},
                                                            {2.20, 2.56},
                                                            {2.32, 2.78},
                                                            {2.50, 3.00},
                                                            {2.64, 3.22},
                                                            {2.82, 3.44},
                                                            {2.96, 3.67}}};
  DamBreakSettings s;
  s.sample_tau = 0.01;
  const auto front = dam_break_front(s);
  ASSERT_FALSE(front.empty());
  for (const auto& [tau, z] : measured) {
    if (tau < 1.4) continue;
    // the sample nearest to the measured time (samples every 0.01 tau)
    const auto& f = front[std::size_t(std::lround(tau / s.sample_tau))];
    std::printf("tau %.2f: Z = %.3f, measured %.2f (%+.1f %%)\n", f.tau, f.z, z, 100 * (f.z - z) / z);
    EXPECT_NEAR(f.z, z, 0.12 * z);
  }
  EXPECT_NEAR(front.back().volume, front.front().volume, 1e-10 * front.front().volume);
}
