// Convection models: the Nusselt correlations against values worked out by hand from their
// formulas (shared/DESIGN.md), the run-time selection by name and its error message.
#include <meltsim/solver/heat/convection.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace meltsim::solver::heat;

TEST(Convection, LiMasonInItsThreeReynoldsRanges) {
  // Re = 100, Pr = 0.7, eps = 1: 2 + 0.6 * 10 * 0.7^(1/3)
  EXPECT_NEAR(li_mason_nusselt(100, 0.7, 1.0), 2 + 6 * 0.887904001742600, 1e-12);
  // Re = 1000, eps = 0.5: 2 + (0.5 sqrt(1000) + 0.02 * 1000^0.8) * 0.5^3.5 * 0.7^(1/3)
  EXPECT_NEAR(li_mason_nusselt(1000, 0.7, 0.5), 2 + (15.8113883008419 + 0.02 * 251.188643150958) * 0.0883883476483184 * 0.887904001742600, 1e-9);
  // Re = 2000, eps = 1: 2 + 4.5e-5 * 2000^1.8
  EXPECT_NEAR(li_mason_nusselt(2000, 0.7, 1.0), 2 + 4.5e-5 * std::pow(2000.0, 1.8), 1e-9);
  EXPECT_DOUBLE_EQ(li_mason_nusselt(0, 0.7, 1.0), 2.0);  // a sphere in still gas
}

TEST(Convection, GunnAtTheLimits) {
  // eps = 1: (7 - 10 + 5)(1 + 0.7 Re^0.2 Pr^(1/3)) + (1.33 - 2.4 + 1.2) Re^0.7 Pr^(1/3)
  const double re = 50, pr3 = 0.887904001742600;
  EXPECT_NEAR(gunn_nusselt(re, 0.7, 1.0), 2 * (1 + 0.7 * std::pow(re, 0.2) * pr3) + 0.13 * std::pow(re, 0.7) * pr3, 1e-12);
  EXPECT_NEAR(gunn_nusselt(0, 0.7, 1.0), 2.0, 1e-15);
  EXPECT_NEAR(gunn_nusselt(0, 0.7, 0.4), 7 - 4 + 0.8, 1e-12);
}

TEST(Convection, ModelsAreChosenByName) {
  ConvectionInput in;
  in.diameter = 3.5e-3, in.speed = 0.1, in.voidfraction = 1, in.density = 0.8, in.viscosity = 2.4e-5;
  in.conductivity = 0.034, in.heat_capacity = 1010;
  EXPECT_EQ(make_convection_model("none")->h(in), 0.0);
  EXPECT_EQ(make_convection_model("fixed", 25)->h(in), 25.0);
  const double re = 0.8 * 0.1 * 3.5e-3 / 2.4e-5, pr = 1010 * 2.4e-5 / 0.034;
  EXPECT_NEAR(make_convection_model("li_mason")->h(in), li_mason_nusselt(re, pr, 1) * 0.034 / 3.5e-3, 1e-12);
  EXPECT_NEAR(make_convection_model("gunn")->h(in), gunn_nusselt(re, pr, 1) * 0.034 / 3.5e-3, 1e-12);
  try {
    make_convection_model("x");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Unknown convection model 'x'. Valid: fixed, gunn, li_mason, none");
  }
}
